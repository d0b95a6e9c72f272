"""`marskit pretrain DATASET_ID ...`: train the sc-VAE on a dataset and save a representation."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
import typer
from rich.table import Table

from marskit.core.device import resolve_device
from marskit.errors import ConfigError
from marskit.representation import pretrain, pretrain_config
from marskit_cli.common import config_option, console, device_option, progress_bar


def pretrain_command(
    dataset: str | None = typer.Argument(
        None, help="Dataset id (see `marskit datasets list`) or folder; not needed with --resume."
    ),
    name: str | None = typer.Option(None, "--name", help="Artifact name; each training makes NAME:vK+1."),
    interval: int | None = typer.Option(None, "--interval", min=1, help="c: actions per window."),
    latent_dim: int | None = typer.Option(None, "--latent-dim", min=1, help="Latent size d1."),
    steps: int | None = typer.Option(None, "--steps", min=0, help="Gradient steps."),
    seed: int | None = typer.Option(None, "--seed", help="Seed of weights, split and batches."),
    kl_weight: float | None = typer.Option(None, "--kl-weight", min=0.0, help="KL weight."),
    beta: float | None = typer.Option(None, "--beta", min=0.0, help="Dynamics weight beta."),
    lr: float | None = typer.Option(None, "--lr", help="Adam learning rate."),
    batch_size: int | None = typer.Option(None, "--batch-size", min=1, help="Windows per step."),
    hidden: int | None = typer.Option(None, "--hidden", min=1, help="Hidden width."),
    reduction: str | None = typer.Option(None, "--reduction", help="sum (default) or mean."),
    patience: int | None = typer.Option(None, "--patience", min=0, help="Early stopping (0 off)."),
    no_scale: bool = typer.Option(False, "--no-scale", help="A c-VAE: no eta condition, no zeta."),
    no_dynamics: bool = typer.Option(False, "--no-dynamics", help="No dynamics head or loss."),
    config_file: Path | None = config_option(),
    device: str = device_option(),
    resume: str | None = typer.Option(
        None, "--resume", help="Continue an interrupted run: its RUN id alone (it keeps its own settings)."
    ),
) -> None:
    """Pretrain the sc-VAE (MARS stage 1) and save a representation artifact."""
    overrides: dict[str, Any] = {
        "interval": interval,
        "latent_dim": latent_dim,
        "steps": steps,
        "seed": seed,
        "kl_weight": kl_weight,
        "beta": beta,
        "lr": lr,
        "batch_size": batch_size,
        "hidden": hidden,
        "reduction": reduction,
        "patience": patience,
        "use_scale": False if no_scale else None,
        "use_dynamics": False if no_dynamics else None,
    }
    try:
        resolve_device(device)
        config = pretrain_config(config_file, overrides, resume)
    except ConfigError as exc:
        raise click.UsageError(str(exc)) from None
    with progress_bar("pretrain") as progress:
        artifact = pretrain(dataset, config, name=name, device=device, progress=progress, resume=resume)
    metrics = artifact.manifest["metrics"]
    console.print(f"representation [bold cyan]{artifact.ref}[/bold cyan] at {artifact.path}")
    console.print(f"run {metrics.get('run_id')}")
    table = Table("metric", "value")
    for key, value in metrics.items():
        if isinstance(value, float) and not key.startswith("quality/"):
            table.add_row(key, f"{value:.4g}")
    console.print(table)
    console.print(headline(metrics))


def headline(metrics: dict[str, Any]) -> str:
    """One line of the quality numbers `marskit inspect` explains (reach, eta response, data error)."""
    get = metrics.get
    if "quality/reach_abs_action" not in metrics:
        return "no quality numbers recorded"
    return (
        f"reach: decoded |a| {get('quality/reach_abs_action'):.3f} "
        f"(data {get('quality/data_abs_action'):.3f}), "
        f"|a| > 0.8 {get('quality/reach_strong_share'):.3f} (data {get('quality/data_strong_share'):.3f}); "
        f"eta range {get('quality/eta_range'):.3f} (data p5-p95 {get('quality/data_eta_span'):.3f}); "
        f"data relative error {get('quality/rel_error_data'):.3f}"
    )
