"""Options and renderers shared by the stage commands."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from marskit.core.runs import ProgressCallback

console = Console()
err_console = Console(stderr=True)

CONFIG_HELP = "TOML file with this stage's config fields; options given on the command line win."
DEVICE_HELP = "Where to train: auto (CUDA if present), cpu or cuda."


def config_option() -> Any:
    return typer.Option(None, "--config", help=CONFIG_HELP, exists=True, dir_okay=False)


def device_option() -> Any:
    return typer.Option("auto", "--device", help=DEVICE_HELP)


@contextlib.contextmanager
def progress_bar(description: str, unit: str = "steps") -> Iterator[ProgressCallback]:
    """A rich progress bar fed by the library's `progress(done, total, metrics)` callback.

    It appears at the first report, so an error raised while a stage checks its inputs is the only
    thing printed.
    """
    columns = [
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(f"{unit} · {{task.fields[rate]}}/s"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        TextColumn("{task.fields[info]}"),
    ]
    progress = Progress(*columns, console=err_console, transient=False)
    task = progress.add_task(description, total=None, rate="-", info="", start=False)

    def update(done: int, total: int, metrics: dict[str, float]) -> None:
        if not progress.live.is_started:
            progress.start()
            progress.start_task(task)
        elapsed = progress.tasks[task].elapsed or 0.0
        rate = f"{done / elapsed:,.0f}" if elapsed > 0.5 else "-"
        info = "  ".join(f"{k} {v:.4g}" for k, v in metrics.items())
        progress.update(task, completed=done, total=total, rate=rate, info=info)

    try:
        yield update
    finally:
        if progress.live.is_started:
            progress.stop()


def show_path(label: str, path: Path | str) -> None:
    console.print(f"{label}: [cyan]{path}[/cyan]")
