"""`marskit artifacts list | verify [REF] | show REF | lineage REF`."""

from __future__ import annotations

import json
from typing import Any

import typer
from rich.markup import escape
from rich.table import Table

from marskit.artifacts import ArtifactStore
from marskit.artifacts.verify import Checked, require_healthy, survey
from marskit_cli.common import console
from marskit_cli.output import emit_json, json_option

REF_HELP = "NAME, NAME:latest, NAME:vK or an artifact folder."
app = typer.Typer(
    help="List, inspect and trace the versioned artifacts under MARSKIT_HOME.", no_args_is_help=True
)


@app.command("list")
def list_artifacts(as_json: bool = json_option()) -> None:
    """Every artifact version with its status (ok, or corrupt: why): name, kind, environment, created."""
    checked = survey()
    if as_json:
        emit_json([c.as_record() for c in checked])
        return
    if not checked:
        console.print("no artifacts yet (they appear after `marskit pretrain` or `marskit finetune`)")
        return
    console.print(checked_table(checked))


def checked_table(checked: list[Checked]) -> Table:
    table = Table("ref", "kind", "environment", "created", "parents", "reach |a| (data)", "status")
    for check, record in ((c, c.as_record()) for c in checked):
        status = record["status"]
        table.add_row(
            record["ref"],
            record["kind"] or "?",
            record["environment"] or "",
            record["created"] or "",
            ", ".join(str(p) for p in record["parents"]),
            _reach((check.manifest or {}).get("metrics", {})),
            status if status == "ok" else f"[red]{escape(status)}[/red]",
        )
    return table


@app.command("verify")
def verify(
    ref: str | None = typer.Argument(None, help=REF_HELP + " Default: every artifact."),
    as_json: bool = json_option(),
) -> None:
    """Check every file hash of one artifact, or of all; exit 1 if any version is corrupt."""
    checked = survey(ref=ref)
    if as_json:
        emit_json([c.as_record() for c in checked])
    elif checked:
        console.print(checked_table(checked))
    require_healthy(checked)


def _reach(metrics: dict[str, Any]) -> str:
    """A representation's decoded mean |a| from uniform latent actions, and the data's (inspect)."""
    if "quality/reach_abs_action" not in metrics:
        return ""
    return f"{metrics['quality/reach_abs_action']:.2f} ({metrics['quality/data_abs_action']:.2f})"


@app.command("show")
def show(ref: str = typer.Argument(..., help=REF_HELP), as_json: bool = json_option()) -> None:
    """The verified manifest of one artifact, as JSON (with --json, nothing but the JSON)."""
    artifact = ArtifactStore().load(ref)
    if as_json:
        emit_json({"ref": artifact.ref, "path": str(artifact.path), "manifest": artifact.manifest})
        return
    console.print(f"[bold]{artifact.ref}[/bold] ({artifact.kind}) at {artifact.path}")
    console.print_json(json.dumps(artifact.manifest))


@app.command("lineage")
def lineage(ref: str = typer.Argument(..., help=REF_HELP), as_json: bool = json_option()) -> None:
    """Walk the parents from an artifact down to the dataset it was trained on."""
    chain = ArtifactStore().lineage(ref)
    if as_json:
        emit_json(chain)
        return
    print_lineage(chain)


def print_lineage(chain: list[dict[str, Any]]) -> None:
    for depth, entry in enumerate(chain):
        arrow = "  " * depth + ("└─ " if depth else "")
        if entry["type"] == "artifact":
            status = f"  ({entry['status']})" if "status" in entry else ""
            console.print(f"{arrow}{entry['kind']} [bold]{entry['ref']}[/bold]{status}")
        else:
            fingerprint = entry.get("fingerprint", "")[:16]
            console.print(f"{arrow}dataset [bold]{entry.get('id')}[/bold]  fingerprint {fingerprint}…")


@app.command("push")
def push_command(
    ref: str = typer.Argument(..., help=REF_HELP),
    repo_id: str = typer.Argument(..., help="Hub model repository, e.g. my-lab/hopper-c8."),
    private: bool = typer.Option(False, "--private", help="Create the repository as private."),
    revision: str | None = typer.Option(
        None, "--revision", help="Branch to push to, made if new (default main)."
    ),
) -> None:
    """Upload a verified artifact (its files and model card) to the Hugging Face Hub (needs marskit[hub])."""
    from marskit.artifacts.hub import push

    url = push(ref, repo_id, private=private, revision=revision)
    console.print(f"pushed {ref} to [cyan]{url}[/cyan]")


@app.command("pull")
def pull_command(
    repo_id: str = typer.Argument(..., help="Hub model repository, e.g. my-lab/hopper-c8."),
    revision: str | None = typer.Option(None, "--revision", help="Branch, tag or commit to download."),
) -> None:
    """Download an artifact from the Hub, verify every hash and import it (needs marskit[hub])."""
    from marskit.artifacts.hub import pull

    artifact, new = pull(repo_id, revision=revision)
    verb = "imported" if new else "already in the store:"
    console.print(f"{verb} [bold]{artifact.ref}[/bold] ({artifact.kind}) at {artifact.path}")
