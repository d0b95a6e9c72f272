"""Entry point: registers every stage's sub-commands on the root app."""

from __future__ import annotations

from marskit_cli import artifacts, datasets, deploy, finetune, pack, report, sweep
from marskit_cli import collect as collect_cli
from marskit_cli import inspect as inspect_cli
from marskit_cli import pretrain as pretrain_cli
from marskit_cli.app import app

artifacts.app.command("pack")(pack.pack_command)
artifacts.app.command("unpack")(pack.unpack_command)
app.add_typer(artifacts.app, name="artifacts")
app.command("collect")(collect_cli.collect_command)
app.add_typer(datasets.app, name="datasets")
app.command("pretrain")(pretrain_cli.pretrain_command)
app.command("inspect")(inspect_cli.inspect_command)
app.command("finetune")(finetune.finetune)
app.command("baseline")(finetune.baseline)
app.command("evaluate")(finetune.evaluate)
app.command("export")(deploy.export_command)
app.command("plot")(report.plot)
app.command("quickstart")(report.quickstart)
app.command("bench")(report.bench)
app.command("sweep")(sweep.sweep)


def main() -> None:
    raise SystemExit(app())
