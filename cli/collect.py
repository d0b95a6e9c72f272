"""`marskit collect ENV_ID --policy ... (--steps N | --episodes N) --seed S --dataset-id ID`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
import typer

from marskit.core.config import config_from_dict, read_toml
from marskit.data.collect import CollectConfig, check_collect, collect_from_config
from marskit.data.policies import REF_HELP
from marskit.errors import ConfigError
from marskit_cli.common import config_option, console, progress_bar
from marskit_cli.datasets import render_summary

POLICY_HELP = (
    "random | colored:BETA (0 white, 1 pink, 2 red) | mix or mix:uniform,hold,bangbang,sine,colored "
    f"(segments of structured signals) | waypoint (PointMaze) | REF {REF_HELP}."
)


def collect_command(
    env_id: str | None = typer.Argument(None, help="Gymnasium id, e.g. Hopper-v5 (or from --recipe)."),
    policy: str | None = typer.Option(None, "--policy", help=POLICY_HELP),
    steps: int | None = typer.Option(None, "--steps", min=1, help="Collect this many steps."),
    episodes: int | None = typer.Option(None, "--episodes", min=1, help="Or this many episodes."),
    seed: int | None = typer.Option(None, "--seed", help="Seeds the environments and the policy."),
    dataset_id: str | None = typer.Option(None, "--dataset-id", help="New Minari id namespace/name-vN."),
    num_envs: int | None = typer.Option(None, "--num-envs", min=1, help="Collect in K processes."),
    description: str | None = typer.Option(None, "--description", help="Stored in the metadata."),
    recipe: Path | None = typer.Option(
        None, "--recipe", exists=True, dir_okay=False, help="A dataset recipe (datasets/*.toml)."
    ),
    config_file: Path | None = config_option(),
) -> None:
    """Collect a Minari dataset with a collection policy (never overwrites an existing id)."""
    options = {
        "env_id": env_id,
        "policy": policy,
        "steps": steps,
        "episodes": episodes,
        "seed": seed,
        "dataset_id": dataset_id,
        "num_envs": num_envs,
        "description": description,
    }
    config = build_config(recipe, config_file, options)
    check_collect(config).close()  # a taken id or a bad policy fails before the progress bar
    budget = f"{config.steps} steps" if config.steps else f"{config.episodes} episodes"
    console.print(f"collecting {budget} of {config.env_id} with {config.policy} -> {config.dataset_id}")
    unit = "steps" if config.steps else "episodes"
    with progress_bar("collect", unit=unit) as progress:
        summary = collect_from_config(config, progress)
    render_summary(summary)


def build_config(recipe: Path | None, config_file: Path | None, options: dict[str, Any]) -> CollectConfig:
    """Recipe, then --config, then the command line; a missing or doubled budget is a usage error."""
    values: dict[str, Any] = {}
    for file in (recipe, config_file):
        if file is not None:
            values.update(read_toml(file))
    given = {k: v for k, v in options.items() if v is not None}
    if "steps" in given or "episodes" in given:  # a budget on the command line replaces the files'
        values.pop("steps", None)
        values.pop("episodes", None)
    values.update(given)
    if ("steps" in values) == ("episodes" in values):
        raise click.UsageError("give exactly one of --steps and --episodes")
    for key, flag in (("env_id", "ENV_ID"), ("dataset_id", "--dataset-id")):
        if key not in values:
            raise click.UsageError(f"missing {flag} (on the command line or in --recipe/--config)")
    try:
        return config_from_dict(CollectConfig, values, source="collect options")
    except ConfigError as exc:
        raise click.UsageError(str(exc)) from None
