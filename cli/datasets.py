"""`marskit datasets list | show ID | download ID | import-d4rl FILE --env ENV_ID --dataset-id ID`."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import typer
from rich.table import Table

from marskit.data.d4rl import import_d4rl
from marskit.data.ids import dataset_folder, store_root
from marskit.data.store import dataset_summary, download_dataset, list_datasets, resolve
from marskit.data.summary import DEFAULT_INTERVAL, DatasetSummary
from marskit.envs.schedules import MAX_INTERVAL
from marskit.errors import DatasetError
from marskit_cli.common import console
from marskit_cli.output import emit_json, json_option

app = typer.Typer(help="List, inspect, download and import Minari datasets.", no_args_is_help=True)
_BAR = 40


def render_summary(summary: DatasetSummary) -> None:
    """The summary table and the eta histogram as a text bar chart."""
    table = Table(show_header=False)
    table.add_column(style="bold")
    table.add_column()
    rows = [
        ("dataset", summary.id),
        ("environment", summary.environment_id or "(none recorded)"),
        ("episodes", f"{summary.episodes:,}"),
        ("steps", f"{summary.steps:,}"),
        ("spaces", f"obs {summary.obs_dim}, act {summary.act_dim}"),
        (
            "return",
            f"mean {summary.return_mean:.4g} ± {summary.return_std:.3g} "
            f"(min {summary.return_min:.4g}, max {summary.return_max:.4g})",
        ),
        ("fingerprint", summary.fingerprint),
    ]
    for key, value in rows:
        table.add_row(key, value)
    console.print(table)
    total = sum(summary.eta_counts)
    console.print(f"eta of the {total:,} windows of c = {summary.interval} (mean {summary.eta_mean:.3f})")
    largest = max(summary.eta_counts, default=0) or 1
    edges = summary.eta_edges
    for i, count in enumerate(summary.eta_counts):
        bar = "█" * round(_BAR * count / largest)
        console.print(f"  {edges[i]:.1f}-{edges[i + 1]:.1f} {bar:<{_BAR}} {count:,}", highlight=False)


@app.command("list")
def list_command(as_json: bool = json_option()) -> None:
    """Datasets in Minari's local store (MINARI_DATASETS_PATH)."""
    found = list_datasets()
    if as_json:
        emit_json([{"id": i, "path": str(dataset_folder(i))} for i in found])
        return
    if not found:
        console.print(f"no datasets in {store_root()} (make one with `marskit collect`)")
        return
    for dataset_id in found:
        console.print(dataset_id, highlight=False)


@app.command("show")
def show(
    dataset: str = typer.Argument(..., help="Dataset id in the Minari store, or a dataset folder."),
    interval: int = typer.Option(
        DEFAULT_INTERVAL, "--interval", min=1, max=MAX_INTERVAL, help="c for the eta histogram."
    ),
    download: bool = typer.Option(False, "--download", help="Download it through Minari if missing."),
    as_json: bool = json_option(),
) -> None:
    """Episodes, steps, spaces, returns, fingerprint and the eta histogram of a dataset."""
    if download:
        try:
            resolve(dataset)
        except DatasetError:
            download_dataset(dataset)
    summary = dataset_summary(dataset, interval)
    if as_json:
        emit_json(dataclasses.asdict(summary))
        return
    render_summary(summary)


@app.command("download")
def download_command(dataset_id: str = typer.Argument(..., help="A remote Minari id.")) -> None:
    """Download a dataset (e.g. D4RL/pointmaze/medium-v2) into the local store through Minari."""
    console.print(f"downloaded {download_dataset(dataset_id)}")


@app.command("import-d4rl")
def import_command(
    file: Path = typer.Argument(..., exists=True, dir_okay=False, help="A legacy D4RL .hdf5 file."),
    env: str | None = typer.Option(None, "--env", help="The matching gymnasium id, e.g. Hopper-v5."),
    dataset_id: str = typer.Option(..., "--dataset-id", help="New Minari id namespace/name-vN."),
    clip_actions: bool = typer.Option(
        False, "--clip-actions", help="Clip actions outside the env's bounds (else refused); recorded."
    ),
) -> None:
    """Split a D4RL file into episodes at terminals/timeouts and write it as a Minari dataset."""
    render_summary(import_d4rl(file, env, dataset_id, clip_actions=clip_actions))
