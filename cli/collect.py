"""`marskit collect ENV_ID --policy ... (--steps N | --episodes N) --seed S --dataset-id ID`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from marskit.core.config import field_help
from marskit.data.collect import CollectConfig, check_collect, collect_config, collect_from_config
from marskit_cli.common import config_option, console, progress_bar
from marskit_cli.datasets import render_summary


def _option(field: str, *flags: str, **kwargs: Any) -> Any:
    """A command-line option for a CollectConfig field, with the field's own help text."""
    return typer.Option(None, *flags, help=field_help(CollectConfig, field), **kwargs)


def collect_command(
    env_id: str | None = typer.Argument(
        None, help=field_help(CollectConfig, "env_id") + " Or from --recipe."
    ),
    policy: str | None = _option("policy", "--policy"),
    steps: int | None = _option("steps", "--steps", min=1),
    episodes: int | None = _option("episodes", "--episodes", min=1),
    seed: int | None = _option("seed", "--seed"),
    dataset_id: str | None = _option("dataset_id", "--dataset-id"),
    num_envs: int | None = _option("num_envs", "--num-envs", min=1),
    description: str | None = _option("description", "--description"),
    recipe: Path | None = typer.Option(
        None, "--recipe", exists=True, dir_okay=False, help="A dataset recipe (datasets/*.toml)."
    ),
    config_file: Path | None = config_option(),
    author: str | None = _option("author", "--author"),
    author_email: str | None = _option("author_email", "--author-email"),
    code_permalink: str | None = _option("code_permalink", "--code-permalink"),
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
        "author": author,
        "author_email": author_email,
        "code_permalink": code_permalink,
    }
    config = collect_config(recipe, config_file, options)
    check_collect(config).close()  # a taken id or a bad policy fails before the progress bar
    budget = f"{config.steps} steps" if config.steps else f"{config.episodes} episodes"
    console.print(f"collecting {budget} of {config.env_id} with {config.policy} -> {config.dataset_id}")
    unit = "steps" if config.steps else "episodes"
    with progress_bar("collect", unit=unit) as progress:
        summary = collect_from_config(config, progress)
    render_summary(summary)
