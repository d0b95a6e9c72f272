"""Output for scripts: `--json` prints one JSON document on stdout and nothing else.

The schemas are documented in docs/scripting.md; keys are only ever added, never renamed.
"""

from __future__ import annotations

import json
from typing import Any

import click
import typer
from rich.console import Console, ConsoleDimensions

JSON_HELP = "Print one JSON document (schema in docs/scripting.md) instead of the table."


def json_option() -> Any:
    return typer.Option(False, "--json", help=JSON_HELP)


def emit_json(document: Any) -> None:
    """Plain JSON on stdout: no colours, no wrapping, whatever the terminal."""
    click.echo(json.dumps(document, indent=2, sort_keys=True, default=str))


class FullWidthWhenPiped(Console):
    """A console that never cuts or wraps values when stdout is not a terminal (a pipe, a file)."""

    @property
    def size(self) -> ConsoleDimensions:
        size = super().size
        return size if self.is_terminal else ConsoleDimensions(100_000, size.height)

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        Console.size.fset(self, new_size)  # type: ignore[attr-defined]
