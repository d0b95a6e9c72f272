"""Options and renderers shared by the stage commands."""

from __future__ import annotations

import contextlib
import datetime
import sys
import time
from collections.abc import Callable, Iterator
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
from marskit_cli.output import FullWidthWhenPiped

console = FullWidthWhenPiped()
err_console = Console(stderr=True)

CONFIG_HELP = "TOML file with this stage's config fields; options given on the command line win."
DEVICE_HELP = "Where to train: auto (CUDA if present), cpu or cuda."


def config_option() -> Any:
    return typer.Option(None, "--config", help=CONFIG_HELP, exists=True, dir_okay=False)


def device_option() -> Any:
    return typer.Option("auto", "--device", help=DEVICE_HELP)


class PlainProgress:
    """Progress as plain lines for logs (a batch job's stdout/stderr in a file): the first report,
    then one line whenever `every_s` seconds or `every_fraction` of the total have passed, and the
    last. Each line: done/total, percent, rate, ETA and the latest metrics."""

    def __init__(
        self,
        description: str,
        unit: str,
        write: Callable[[str], None],
        every_s: float = 10.0,
        every_fraction: float = 0.05,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.description, self.unit, self.write, self.clock = description, unit, write, clock
        self.every_s, self.every_fraction = every_s, every_fraction
        self._start: tuple[float, int] | None = None  # (time, done) at the first report
        self._last: tuple[float, int] = (0.0, 0)
        self._finished = False

    def __call__(self, done: int, total: int, metrics: dict[str, float]) -> None:
        now = self.clock()
        if self._start is None:
            self._start = (now, done)
        elif self._finished or not self._due(now, done, total):
            return
        self._last = (now, done)
        self._finished = bool(total) and done >= total
        self.write(self.line(now, done, total, metrics))

    def _due(self, now: float, done: int, total: int) -> bool:
        last_time, last_done = self._last
        step = self.every_fraction * total if total else float("inf")
        return now - last_time >= self.every_s or done - last_done >= step or (total > 0 and done >= total)

    def line(self, now: float, done: int, total: int, metrics: dict[str, float]) -> str:
        assert self._start is not None
        elapsed, advanced = now - self._start[0], done - self._start[1]
        rate = advanced / elapsed if elapsed > 0 else 0.0
        parts = [f"{self.description}: {done:,}/{total:,} {self.unit}" if total else f"{done:,} {self.unit}"]
        if total:
            parts[0] += f" ({100 * done / total:.0f}%)"
        if rate > 0:
            parts.append(f"{rate:,.0f} {self.unit}/s")
            if total:
                parts.append(f"ETA {datetime.timedelta(seconds=round(max(total - done, 0) / rate))}")
        parts += [f"{k} {v:.4g}" for k, v in metrics.items()]
        return "  ".join(parts)


@contextlib.contextmanager
def progress_bar(description: str, unit: str = "steps") -> Iterator[ProgressCallback]:
    """A rich progress bar fed by the library's `progress(done, total, metrics)` callback, or plain
    lines at a steady pace (`PlainProgress`) when stderr is not a terminal.

    It appears at the first report, so an error raised while a stage checks its inputs is the only
    thing printed.
    """
    if not err_console.is_terminal:
        yield PlainProgress(description, unit, _write_line)
        return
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


def _write_line(line: str) -> None:
    print(line, file=sys.stderr, flush=True)
