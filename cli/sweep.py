"""`marskit sweep SPEC.toml`: many trials here or on a Ray cluster, resumable, results as they arrive."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import click
import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from marskit.errors import ConfigError
from marskit.sweep import LocalBackend, SweepInterrupted, SweepProgress, load_spec, run_sweep
from marskit_cli.app import Terminated
from marskit_cli.common import console, device_option, show_path


def sweep(
    spec: Path = typer.Argument(..., help="Sweep spec (TOML): the grid of trials, see docs/sweeps.md."),
    backend: str = typer.Option("local", "--backend", help="local: processes here; ray: Ray tasks."),
    address: str = typer.Option(
        None, "--address", help="Ray cluster: auto, HOST:PORT or ray://HOST:PORT (default: start one here)."
    ),
    workers: int = typer.Option(2, "--workers", min=1, help="Trials at once (local: one per core)."),
    out: Path = typer.Option(None, "--out", help="Folder for results.jsonl, results.md, curves.png."),
    cpus_per_trial: float = typer.Option(1.0, "--cpus-per-trial", min=0.01, help="Ray: CPUs per trial."),
    gpus_per_trial: float = typer.Option(0.0, "--gpus-per-trial", min=0.0, help="Ray: GPU share per trial."),
    device: str = device_option(),
) -> None:
    """Run every trial of a spec (skipping finished ones, resuming interrupted ones) and tabulate them."""
    if backend not in ("local", "ray"):
        raise typer.BadParameter(f"{backend!r} is not local or ray", param_hint="--backend")
    try:
        parsed = load_spec(spec)
        folder = out or Path("sweeps") / parsed.name
        chosen = _backend(backend, address, workers, cpus_per_trial, gpus_per_trial)
        display = Display()
        with display:
            result = run_sweep(parsed, folder, chosen, device=device, on_progress=display, source=str(spec))
    except ConfigError as exc:
        raise click.UsageError(str(exc)) from None
    except SweepInterrupted as exc:
        click.echo(f"marskit: {exc}: marskit sweep {spec} --out {folder}", err=True)
        sys.exit(143 if isinstance(exc.__cause__, Terminated) else 130)
    progress = result.progress
    summary = f"{progress.finished} trials run, {progress.skipped} already done, {progress.failed} failed"
    console.print(summary, highlight=False)
    console.print(result.tables.read_text(), highlight=False)
    show_path("results", result.results)
    if result.curves is not None:
        show_path("plot", result.curves)
    if progress.failed:
        sys.exit(1)


def _backend(name: str, address: str | None, workers: int, cpus: float, gpus: float) -> Any:
    if name == "local":
        if address is not None:
            raise typer.BadParameter("--address needs --backend ray", param_hint="--address")
        return LocalBackend(workers)
    from marskit.sweep.ray_backend import RayBackend

    return RayBackend(address, workers=workers, cpus_per_trial=cpus, gpus_per_trial=gpus)


def describe(record: dict[str, Any]) -> str:
    """One plain line per finished trial."""
    took = f" ({record['wall_seconds']:.0f} s)" if record.get("wall_seconds") is not None else ""
    if record.get("status") != "ok":
        return f"{record['trial']}: failed: {record.get('error')}"
    final, best = record["final_return"], record["best_return"]
    return f"{record['trial']}: final return {final:.1f}, best {best:.1f}{took}"


class Display:
    """A progress bar (trials done / running / failed, ETA) on a terminal; plain lines otherwise."""

    def __init__(self) -> None:
        self.live = sys.stdout.isatty()
        self.started = time.monotonic()
        self.bar = Progress(
            TextColumn("[bold]trials"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[info]}"),
            TimeElapsedColumn(),
            console=console,
        )
        self.task = self.bar.add_task("trials", total=None, info="")

    def __enter__(self) -> Display:
        if self.live:
            self.bar.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.live:
            self.bar.stop()

    def __call__(self, progress: SweepProgress) -> None:
        done = progress.finished + progress.failed
        if progress.record is not None:
            line = f"[{done + progress.skipped}/{progress.total}] {describe(progress.record)}"
        elif progress.event.startswith("start"):
            line = ""  # a trial's start shows in the running count
        else:
            line = progress.event  # datasets and representations made, retries, interruptions
        if line:
            (self.bar.console if self.live else console).print(line, highlight=False, soft_wrap=True)
        left = progress.total - progress.skipped - done
        elapsed = time.monotonic() - self.started
        eta = f"ETA {elapsed / done * left:.0f} s" if done and left else ""
        info = f"running {progress.running} · failed {progress.failed} · {eta}"
        self.bar.update(self.task, total=progress.total, completed=done + progress.skipped, info=info)
