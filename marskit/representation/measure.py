"""`measure_quality`: the whole `marskit inspect` report for a representation, a dataset and a policy.

The dataset defaults to the representation's parent dataset; its windows are split as pretraining
split them (same seed and validation share, read from the artifact's config), so the data
reconstruction error is measured on windows the representation was not trained on.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from marskit.data.windows import Windows, make_windows
from marskit.errors import CompatibilityError, DatasetError
from marskit.representation.families import simulate_families
from marskit.representation.quality import Measurable, Quality, quality_from_windows

FAMILY_WINDOWS = 256


def parent_dataset(rep: Measurable) -> str:
    """The id of the dataset the representation was pretrained on (from its manifest's parents)."""
    parents = rep.artifact.manifest.get("parents", []) if rep.artifact is not None else []
    for parent in parents:
        if parent.get("type") == "dataset" and parent.get("id"):
            return str(parent["id"])
    raise DatasetError("the representation records no parent dataset; name one with --dataset")


def held_out(rep: Measurable, windows: Windows, same_data: bool) -> Windows:
    """The validation windows of pretraining when `windows` is its data, otherwise all of them."""
    config = rep.artifact.manifest.get("config", {}) if rep.artifact is not None else {}
    fraction = float(config.get("val_fraction", 0.0))
    if not same_data or fraction <= 0:
        return windows
    _, val = windows.split(fraction, int(config.get("seed", 0)))
    return val if len(val) else windows


def measure_quality(
    rep: Measurable,
    dataset: str | None = None,
    seed: int = 0,
    policy: Any = None,
    episodes: int = 2,
    families: bool = True,
) -> Quality:
    """Reach, eta response, reconstruction (data + reference families) and, with `policy`, replay."""
    from marskit.data.store import open_dataset

    parent = None if rep.artifact is None else _maybe_parent(rep)
    dataset_id = dataset or parent_dataset(rep)
    loaded = open_dataset(dataset_id)
    env = loaded.environment
    rep.check_compatible(int(env["obs_dim"]), int(env["act_dim"]))
    low, high = rep.action_low, rep.action_high
    windows = make_windows(loaded.episodes, rep.interval, low, high)
    windows = held_out(rep, windows, same_data=loaded.id == parent)
    reference = {}
    if families and env.get("id"):
        reference = simulate_families(str(env["id"]), rep.interval, low, high, FAMILY_WINDOWS, seed)
    result = quality_from_windows(rep, windows, seed, reference)
    extra = {"dataset": loaded.id, "environment": env.get("id")}
    if policy is None:
        return dataclasses.replace(result, extra=extra)
    from marskit.representation.replay import replay

    if env.get("id") and policy.environment.get("id") not in (None, env.get("id")):
        raise CompatibilityError(
            f"the policy acts in {policy.environment.get('id')}, the dataset is of {env.get('id')}"
        )
    replayed = replay(rep, policy, episodes=episodes, seed=10_000 + seed)
    extra["policy"] = getattr(policy, "ref", None)
    return dataclasses.replace(result, replay=replayed, extra=extra)


def _maybe_parent(rep: Measurable) -> str | None:
    try:
        return parent_dataset(rep)
    except DatasetError:
        return None


def format_number(value: float) -> str:
    return "nan" if not np.isfinite(value) else f"{value:.3f}"
