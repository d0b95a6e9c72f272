"""Entry point: registers every stage's sub-commands on the root app."""

from __future__ import annotations

from marskit_cli import artifacts, finetune
from marskit_cli.app import app

app.add_typer(artifacts.app, name="artifacts")
app.command("finetune")(finetune.finetune)
app.command("baseline")(finetune.baseline)
app.command("evaluate")(finetune.evaluate)


def main() -> None:
    app()
