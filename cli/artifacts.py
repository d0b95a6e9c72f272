"""`marskit artifacts list | show REF | lineage REF`."""

from __future__ import annotations

import json
from typing import Any

import typer
from rich.table import Table

from marskit.artifacts import ArtifactStore
from marskit_cli.common import console

REF_HELP = "NAME, NAME:latest, NAME:vK or an artifact folder."
app = typer.Typer(
    help="List, inspect and trace the versioned artifacts under MARSKIT_HOME.", no_args_is_help=True
)


@app.command("list")
def list_artifacts() -> None:
    """Every artifact version: name, kind, environment, created, headline metric."""
    artifacts = ArtifactStore().list()
    if not artifacts:
        console.print("no artifacts yet (they appear after `marskit pretrain` or `marskit finetune`)")
        return
    table = Table("ref", "kind", "environment", "created", "parents")
    for artifact in artifacts:
        parents = ", ".join(p.get("ref") or p.get("id", "?") for p in artifact.manifest["parents"])
        table.add_row(
            artifact.ref,
            artifact.kind,
            artifact.manifest["environment"].get("id", ""),
            artifact.manifest["created"],
            parents,
        )
    console.print(table)


@app.command("show")
def show(ref: str = typer.Argument(..., help=REF_HELP)) -> None:
    """The verified manifest of one artifact, as JSON."""
    artifact = ArtifactStore().load(ref)
    console.print(f"[bold]{artifact.ref}[/bold] ({artifact.kind}) at {artifact.path}")
    console.print_json(json.dumps(artifact.manifest))


@app.command("lineage")
def lineage(ref: str = typer.Argument(..., help=REF_HELP)) -> None:
    """Walk the parents from an artifact down to the dataset it was trained on."""
    print_lineage(ArtifactStore().lineage(ref))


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
