"""`marskit pretrain DATASET_ID ...`: train the sc-VAE on a dataset and save a representation."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer
from rich.table import Table

from marskit.core.config import field_help
from marskit.core.device import resolve_device
from marskit.representation import RepresentationConfig, pretrain, pretrain_config
from marskit_cli.common import config_option, console, device_option, progress_bar


def _option(field: str, flag: str, **kwargs: Any) -> Any:
    """A command-line option for a RepresentationConfig field, with the field's own help text."""
    return typer.Option(None, flag, help=field_help(RepresentationConfig, field), **kwargs)


OPTION_FIELDS = (
    "interval", "latent_dim", "steps", "seed", "kl_weight", "beta", "lr", "batch_size", "hidden",
    "reduction", "patience", "eta_weight", "encoder_condition",
)  # fmt: skip


def pretrain_command(
    dataset: str | None = typer.Argument(
        None, help="Dataset id (see `marskit datasets list`) or folder; not needed with --resume."
    ),
    name: str | None = typer.Option(None, "--name", help="Artifact name; each training makes NAME:vK+1."),
    interval: int | None = _option("interval", "--interval", min=1),
    latent_dim: int | None = _option("latent_dim", "--latent-dim", min=1),
    steps: int | None = _option("steps", "--steps", min=0),
    seed: int | None = _option("seed", "--seed"),
    kl_weight: float | None = _option("kl_weight", "--kl-weight", min=0.0),
    beta: float | None = _option("beta", "--beta", min=0.0),
    lr: float | None = _option("lr", "--lr"),
    batch_size: int | None = _option("batch_size", "--batch-size", min=1),
    hidden: int | None = _option("hidden", "--hidden", min=1),
    reduction: str | None = _option("reduction", "--reduction"),
    patience: int | None = _option("patience", "--patience", min=0),
    eta_weight: float | None = _option("eta_weight", "--eta-weight", min=0.0),
    encoder_condition: str | None = _option("encoder_condition", "--encoder-condition"),
    no_scale: bool = typer.Option(False, "--no-scale", help="A c-VAE: no eta condition, no zeta."),
    no_dynamics: bool = typer.Option(False, "--no-dynamics", help="No dynamics head or loss."),
    config_file: Path | None = config_option(),
    device: str = device_option(),
    resume: str | None = typer.Option(
        None, "--resume", help="Continue an interrupted run: its RUN id alone (it keeps its own settings)."
    ),
) -> None:
    """Pretrain the sc-VAE (MARS stage 1) and save a representation artifact."""
    given = locals()
    overrides: dict[str, Any] = {field: given[field] for field in OPTION_FIELDS}
    overrides["use_scale"] = False if no_scale else None
    overrides["use_dynamics"] = False if no_dynamics else None
    resolve_device(device)  # a bad --device fails before the dataset is read
    config = pretrain_config(config_file, overrides, resume)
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
