"""Model cards and Hub round trips, offline: a local folder laid out as a Hub snapshot."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit.artifacts.card import CARD
from marskit.artifacts.hub import import_folder, pull, push, upload_plan
from marskit.errors import ArtifactError
from marskit_cli.main import app

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "representation-v1"


def save_policy_like(store: ArtifactStore):
    return store.save(
        kind="policy",
        name="mars-hopper",
        tensors={"actor.net.0.weight": torch.ones(4, 11)},
        model_config={
            "method": "mars",
            "algo": "td3",
            "sequence_length": 8,
            "representation": {"latent_dim": 6},
        },
        config={"steps": 100},
        metrics={"eval/return_mean": 1007.25, "run": "finetune-x"},
        environment={"id": "Hopper-v5", "obs_dim": 11, "act_dim": 3},
        parents=[
            {"type": "artifact", "kind": "representation", "ref": "hopper-c8:v2", "manifest_sha256": "f" * 64}
        ],
    )


class FakeHub:
    """Stands in for huggingface_hub.HfApi: an 'upload' lays the files out as a Hub snapshot would."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.uploaded: list[str] = []

    def create_repo(self, *, repo_id: str, **_: object) -> None:
        (self.root / repo_id).mkdir(parents=True, exist_ok=True)

    def upload_folder(
        self, *, repo_id: str, folder_path: str, allow_patterns: list[str], **_: object
    ) -> None:
        repo = self.root / repo_id
        for name in allow_patterns:
            shutil.copyfile(Path(folder_path) / name, repo / name)
        self.uploaded = list(allow_patterns)
        (repo / ".gitattributes").write_text("*.safetensors filter=lfs diff=lfs merge=lfs -text\n")
        (repo / ".cache" / "huggingface").mkdir(parents=True)
        (repo / ".cache" / "huggingface" / "model.safetensors.lock").write_text("")
        (repo / ".huggingface").mkdir()

    def download(self, repo_id: str, revision: str | None) -> Path:
        return self.root / repo_id


def test_the_card_is_written_listed_and_says_what_the_artifact_is() -> None:
    artifact = save_policy_like(ArtifactStore())
    card = (artifact.path / CARD).read_text()
    assert CARD in artifact.manifest["files"]
    for expected in (
        "library_name: marskit",
        "policy",
        "`Hopper-v5`",
        "| interval c | 8 |",
        "| latent size | 6 |",
    ):
        assert expected in card
    assert "hopper-c8:v2" in card and "1007" in card and "safetensors.numpy" in card
    (artifact.path / CARD).write_text(card + "edited\n")
    with pytest.raises(ArtifactError, match=r"README\.md is corrupt"):
        ArtifactStore().load("mars-hopper")


def test_hub_round_trip_through_a_snapshot_folder(tmp_path: Path) -> None:
    source = ArtifactStore(tmp_path / "lab-a")
    artifact = save_policy_like(source)
    hub = FakeHub(tmp_path / "hub")
    push("mars-hopper", "lab/mars-hopper", store=source, api=hub)
    assert (
        hub.uploaded
        == upload_plan(artifact)
        == ["README.md", "config.json", "manifest.json", "model.safetensors"]
    )
    snapshot = hub.download("lab/mars-hopper", None)
    assert ArtifactStore().load(snapshot).ref == "mars-hopper:v1"  # the snapshot itself loads

    target = ArtifactStore(tmp_path / "lab-b")
    pulled, new = pull("lab/mars-hopper", store=target, download=hub.download)
    assert new and pulled.ref == "mars-hopper:v1" and pulled.path.parent.parent == target.root
    assert (pulled.path / "manifest.json").read_bytes() == (artifact.path / "manifest.json").read_bytes()
    assert not (pulled.path / ".gitattributes").exists()
    again, new = pull("lab/mars-hopper", store=target, download=hub.download)
    assert not new and again.path == pulled.path

    (snapshot / "notes.txt").write_text("not part of the artifact")
    with pytest.raises(ArtifactError, match=r"notes\.txt is not listed"):
        ArtifactStore().load(snapshot)


def test_a_different_artifact_under_a_taken_ref_is_refused(tmp_path: Path) -> None:
    theirs = save_policy_like(ArtifactStore(tmp_path / "theirs"))
    ours = ArtifactStore(tmp_path / "ours")
    ours.save(kind="policy", name="mars-hopper", tensors={"w": torch.zeros(2)}, model_config={}, config={})
    with pytest.raises(ArtifactError, match=r"already exists .* different artifact"):
        import_folder(theirs.path, ours)


def test_the_golden_artifact_without_a_card_imports_and_loads(tmp_path: Path) -> None:
    store = ArtifactStore(tmp_path / "store")
    artifact, new = import_folder(GOLDEN, store)
    assert new and artifact.ref == "golden:v1" and CARD not in artifact.manifest["files"]


def test_cli_pull_without_the_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "huggingface_hub", None)  # as if not installed
    result = CliRunner().invoke(app, ["artifacts", "pull", "lab/x"])
    assert result.exit_code == 1
    assert 'pip install "marskit[hub]"' in result.output and len(result.output.strip().splitlines()) == 1


def test_card_mentions_the_training_dataset_fingerprint() -> None:
    artifact = ArtifactStore().save(
        kind="representation",
        name="enc",
        tensors={"w": torch.ones(1)},
        model_config={"interval": 4, "latent_dim": 3},
        config={},
        parents=[{"type": "dataset", "id": "hopper/random-v0", "fingerprint": "ab" * 32}],
    )
    card = (artifact.path / CARD).read_text()
    assert "hopper/random-v0" in card and "ab" * 32 in card and "| interval c | 4 |" in card
    assert json.loads((artifact.path / "manifest.json").read_text())["files"][CARD]
    policy = ArtifactStore().save(
        kind="policy",
        name="pol",
        tensors={"w": torch.ones(1)},
        model_config={"sequence_length": 4, "schedule": "constant:4", "representation": {"latent_dim": 3}},
        config={},
        parents=[artifact.as_parent()],
    )
    card = (policy.path / CARD).read_text()  # a policy's data is its representation's
    assert "`hopper/random-v0` (through representation `enc:v1`), fingerprint `" + "ab" * 32 in card
