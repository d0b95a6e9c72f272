"""Entry point: registers every stage's sub-commands on the root app."""

from __future__ import annotations

from marskit_cli import artifacts, finetune
from marskit_cli import pretrain as pretrain_cli
from marskit_cli.app import app

app.add_typer(artifacts.app, name="artifacts")
app.command("pretrain")(pretrain_cli.pretrain_command)
app.command("finetune")(finetune.finetune)
app.command("baseline")(finetune.baseline)
app.command("evaluate")(finetune.evaluate)


def main() -> None:
    app()
