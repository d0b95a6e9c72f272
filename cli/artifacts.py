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
    table = Table("ref", "kind", "environment", "created", "parents", "reach |a| (data)")
    for artifact in artifacts:
        parents = ", ".join(p.get("ref") or p.get("id", "?") for p in artifact.manifest["parents"])
        table.add_row(
            artifact.ref,
            artifact.kind,
            artifact.manifest["environment"].get("id", ""),
            artifact.manifest["created"],
            parents,
            _reach(artifact.manifest.get("metrics", {})),
        )
    console.print(table)


def _reach(metrics: dict[str, Any]) -> str:
    """A representation's decoded mean |a| from uniform latent actions, and the data's (inspect)."""
    if "quality/reach_abs_action" not in metrics:
        return ""
    return f"{metrics['quality/reach_abs_action']:.2f} ({metrics['quality/data_abs_action']:.2f})"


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
