"""The model card (`README.md`) of an artifact: what it is, what made it, how to load it.

The card is written into every new version before the manifest, so the manifest lists and hashes it
like any other file; a Hugging Face Hub repository shows it as the model's page. It is built from
the same values the manifest records, so it never says anything the manifest does not.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from marskit.artifacts.hashing import sha256_file
from marskit.artifacts.manifest import MANIFEST, read_manifest
from marskit.errors import ArtifactError

CARD = "README.md"
_HEADLINE = (
    "eval/return_mean",
    "eval/return_std",
    "eval/smoothness",
    "env_steps",
    "validation/loss",
    "validation/relative_error",
    "validation/zeta",
    "steps_done",
)


def model_card(
    *,
    kind: str,
    name: str,
    version: int,
    model_config: dict[str, Any],
    config: dict[str, Any],
    metrics: dict[str, Any],
    environment: dict[str, Any],
    parents: list[dict[str, Any]],
    root: Path | None = None,
) -> str:
    """The Markdown text of `README.md`, with the Hub's YAML front matter; `root` is the store the
    parents live in (a policy's training data is its representation's dataset)."""
    env_id = environment.get("id") or "unknown"
    interval, latent_dim = _interval_and_latent(kind, model_config)
    lines = [
        "---",
        "library_name: marskit",
        "tags:",
        *(f"- {tag}" for tag in ("reinforcement-learning", "marskit", kind)),
        "---",
        "",
        f"# {name}:v{version}",
        "",
        f"A marskit **{kind}** artifact for `{env_id}`.",
        "",
        "| field | value |",
        "| --- | --- |",
        f"| kind | {kind} |",
        f"| environment | `{env_id}` (obs_dim {environment.get('obs_dim')}, "
        f"act_dim {environment.get('act_dim')}) |",
        f"| interval c | {interval if interval is not None else 'n/a'} |",
        f"| latent size | {latent_dim if latent_dim is not None else 'n/a'} |",
    ]
    if kind == "policy":
        lines.append(f"| method / algorithm | {model_config.get('method')} / {model_config.get('algo')} |")
        lines.append(f"| schedule | `{model_config.get('schedule')}` |")
    lines += ["", "## Training data", "", *_training_data(parents, root), ""]
    lines += ["## Lineage", "", *_lineage(parents), ""]
    lines += ["## Headline metrics", "", *_metrics(metrics), ""]
    lines += _loading(kind, name)
    return "\n".join(lines) + "\n"


def _interval_and_latent(kind: str, model_config: dict[str, Any]) -> tuple[Any, Any]:
    if kind == "representation":
        return model_config.get("interval"), model_config.get("latent_dim")
    representation = model_config.get("representation") or {}
    return model_config.get("sequence_length"), representation.get("latent_dim")


def _training_data(parents: list[dict[str, Any]], root: Path | None) -> list[str]:
    """The datasets below this artifact: its own, and those of its artifact parents that are in
    `root` with the manifest hash the child recorded."""
    lines, frontier, via = [], list(parents), {}
    while frontier:
        parent = frontier.pop(0)
        if parent.get("type") == "dataset":
            through = f" (through {via[id(parent)]})" if id(parent) in via else ""
            lines.append(
                f"- Minari dataset `{parent.get('id')}`{through}, fingerprint `{parent.get('fingerprint')}`"
            )
            continue
        grand = _parents_of(parent, root)
        for entry in grand:
            via[id(entry)] = f"{parent.get('kind')} `{parent.get('ref')}`"
        frontier += grand
    return lines or ["None recorded: trained online in the environment, with no pretrained parent."]


def _parents_of(parent: dict[str, Any], root: Path | None) -> list[dict[str, Any]]:
    name, _, tag = str(parent.get("ref", "")).partition(":v")
    if root is None or not tag.isdigit():
        return []
    folder = root / name / f"v{tag}"
    try:
        manifest = read_manifest(folder)
    except ArtifactError:
        return []
    if sha256_file(folder / MANIFEST) != parent.get("manifest_sha256"):  # as `Artifact.as_parent` hashes
        return []
    return list(manifest.get("parents", []))


def _lineage(parents: list[dict[str, Any]]) -> list[str]:
    if not parents:
        return ["No parents recorded."]
    lines = []
    for parent in parents:
        if parent.get("type") == "dataset":
            lines.append(
                f"- dataset `{parent.get('id')}` (Minari), fingerprint `{parent.get('fingerprint')}`"
            )
        else:
            lines.append(
                f"- {parent.get('kind')} artifact `{parent.get('ref')}`, manifest sha256 "
                f"`{parent.get('manifest_sha256')}`"
            )
    return lines


def _metrics(metrics: dict[str, Any]) -> list[str]:
    shown = [(k, metrics[k]) for k in _HEADLINE if k in metrics]
    if not shown:
        return ["No metrics recorded."]
    rows = ["| metric | value |", "| --- | --- |"]
    for key, value in shown:
        rows.append(f"| {key} | {value:.4g} |" if isinstance(value, float) else f"| {key} | {value} |")
    return [*rows, "", "Every metric is in `manifest.json` under `metrics`."]


def _loading(kind: str, name: str) -> list[str]:
    loader = "load_policy" if kind == "policy" else "load_representation"
    use = (
        "sequence = policy.act(obs)  # (c, act_dim): the actions until the next observation"
        if kind == "policy"
        else "u = model.decode(obs, latent_action)  # latent_action in [-1, 1]^(latent_dim + 1)"
    )
    variable = "policy" if kind == "policy" else "model"
    return [
        "## Loading",
        "",
        "With marskit installed (`marskit artifacts pull REPO_ID` imports a Hub copy into its store):",
        "",
        "```python",
        f"from marskit import {loader}",
        "",
        f'{variable} = {loader}("{name}")  # or the path of this folder; every sha256 is verified',
        use,
        "```",
        "",
        "Without marskit, with `json` and `safetensors` only:",
        "",
        "```python",
        "import hashlib, json, pathlib",
        "from safetensors.numpy import load_file",
        "",
        'folder = pathlib.Path(".")  # this folder',
        'manifest = json.loads((folder / "manifest.json").read_text())',
        'for file, digest in manifest["files"].items():',
        "    assert hashlib.sha256((folder / file).read_bytes()).hexdigest() == digest, file",
        'config = json.loads((folder / "config.json").read_text())  # what rebuilds the model',
        'tensors = load_file(folder / "model.safetensors")  # every weight, by name',
        "```",
        "",
        "The tensor names and the forward pass are described in marskit's docs/artifacts.md and "
        "docs/representation.md.",
    ]
