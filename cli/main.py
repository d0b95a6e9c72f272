"""Entry point: registers every stage's sub-commands on the root app."""

from __future__ import annotations

from marskit_cli import artifacts
from marskit_cli.app import app

app.add_typer(artifacts.app, name="artifacts")


def main() -> None:
    app()
