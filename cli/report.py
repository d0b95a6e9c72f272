"""`marskit plot` and `marskit quickstart`."""

from __future__ import annotations

import sys
from pathlib import Path

import click
import typer

from marskit.bench import compare
from marskit.core.extras import install_hint
from marskit.plots import plot_runs
from marskit.quickstart import QuickstartConfig
from marskit.quickstart import quickstart as run_quickstart
from marskit.sweep import SweepInterrupted
from marskit_cli.artifacts import print_lineage
from marskit_cli.common import console, progress_bar, show_path
from marskit_cli.sweep import Display


def plot(
    refs: list[str] = typer.Argument(..., help="Run ids or folders, or policy refs (their runs)."),
    out: Path = typer.Option(Path("learning-curves.png"), "--out", help="PNG file to write."),
) -> None:
    """Learning curves against environment steps: mean and std band over seeds, one line per method."""
    show_path("plot", plot_runs(refs, out))


def quickstart(
    env: str = typer.Option("Hopper-v5", "--env", help="Environment of every stage."),
    finetune_steps: int = typer.Option(40_000, "--finetune-steps", min=1, help="MARS-TD3 env steps."),
    pretrain_steps: int = typer.Option(3_000, "--pretrain-steps", min=1, help="sc-VAE gradient steps."),
    dataset_steps: int = typer.Option(20_000, "--dataset-steps", min=1, help="Random-policy steps."),
    seed: int = typer.Option(0, "--seed", help="Seed of every stage."),
) -> None:
    """The whole pipeline on a small default (a few minutes on 2 CPU cores): collect a random
    dataset, pretrain the sc-VAE, finetune MARS-TD3 at constant:8, evaluate, plot."""
    config = QuickstartConfig(
        env_id=env,
        finetune_steps=finetune_steps,
        pretrain_steps=pretrain_steps,
        dataset_steps=dataset_steps,
        seed=seed,
    )
    result = run_quickstart(config, lambda what, unit: progress_bar(what, unit=unit))
    console.print(f"dataset [bold]{result.dataset_id}[/bold]")
    console.print(f"representation [bold]{result.representation.ref}[/bold]")
    console.print(f"policy [bold]{result.policy.ref}[/bold]")
    print_lineage(result.lineage)
    evaluation = result.evaluation
    console.print(
        f"evaluation return {evaluation.mean_return:.1f} ± {evaluation.std_return:.1f} "
        f"over {len(evaluation.returns)} episodes (constant:8)"
    )
    if result.plot is not None:
        show_path("learning curve", result.plot)
    else:
        console.print(f"no learning curve: plotting needs matplotlib ({install_hint('matplotlib')})")


def bench(
    env: str = typer.Option("Hopper-v5", "--env", help="Environment id."),
    schedule: str = typer.Option("constant:8", "--schedule", help="Interval schedule of every method."),
    methods: str = typer.Option("mars,ideal,frameskip,advance", "--methods", help="Comma-separated."),
    seeds: int = typer.Option(3, "--seeds", min=1, help="Seeds 0..N-1 of every method."),
    steps: int = typer.Option(300_000, "--steps", min=1, help="Environment steps of every run."),
    representation: str = typer.Option(
        None, "--representation", help="MARS representation ref (default: collect and pretrain one)."
    ),
    workers: int = typer.Option(2, "--workers", min=1, help="Runs at once (one per core)."),
    out: Path = typer.Option(
        Path("bench"), "--out", help="Folder for results.jsonl, results.md and curves.png."
    ),
) -> None:
    """Compare methods over seeds: a markdown table of final returns and a learning-curve plot.

    A preset of `marskit sweep`: run it again with the same --out and finished runs are skipped."""
    chosen = [m.strip() for m in methods.split(",") if m.strip()]
    unknown = sorted(set(chosen) - {"mars", "ideal", "frameskip", "advance"})
    if unknown:
        raise typer.BadParameter(f"unknown method(s) {', '.join(unknown)}", param_hint="--methods")

    try:
        with Display() as display:
            table, plot_path = compare(
                env,
                schedule,
                chosen,
                list(range(seeds)),
                steps,
                representation=representation,
                workers=workers,
                out=out,
                on_progress=display,
            )
    except SweepInterrupted as exc:
        click.echo(f"marskit: {exc}: the same marskit bench command", err=True)
        sys.exit(130)
    console.print(table)
    show_path("results", out / "results.md")
    if plot_path is not None:
        show_path("plot", plot_path)
