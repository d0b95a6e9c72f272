"""`marskit artifacts pack REF FILE.tar` and `marskit artifacts unpack FILE.tar`: artifacts that travel."""

from __future__ import annotations

from pathlib import Path

import typer

from marskit.archive import pack, unpack
from marskit_cli.artifacts import REF_HELP
from marskit_cli.common import console


def pack_command(
    ref: str = typer.Argument(..., help=f"The artifact to pack: {REF_HELP}"),
    file: Path = typer.Argument(..., help="The archive to write (a tar file).", dir_okay=False),
    with_parents: bool = typer.Option(
        False, "--with-parents", help="Also pack the lineage: parent artifacts and the dataset."
    ),
) -> None:
    """Pack an artifact (with its hashes) into one tar archive, to unpack into another store."""
    for entry in pack([ref], file, with_parents=with_parents):
        console.print(f"packed {entry.type} [bold]{entry.ref}[/bold]")
    console.print(f"archive: [cyan]{file}[/cyan]")


def unpack_command(
    file: Path = typer.Argument(..., help="Archive made by `marskit artifacts pack`.", dir_okay=False),
) -> None:
    """Verify every hash in an archive, then add its versions to this store (never overwriting one)."""
    for entry in unpack(file):
        console.print(f"{entry.status} {entry.type} [bold]{entry.ref}[/bold]")
