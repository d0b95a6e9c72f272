"""Small datasets written through the library, for the data tests."""

from __future__ import annotations

import numpy as np

from marskit.data.collect import collect
from marskit.data.episodes import Episode
from marskit.data.summary import DatasetSummary


def hopper(dataset_id: str = "tests/hopper-v0", steps: int = 300, seed: int = 3, **kwargs) -> DatasetSummary:
    return collect(
        "Hopper-v5", "random", steps=steps, episodes=None, seed=seed, dataset_id=dataset_id, **kwargs
    )


def same_episodes(a: list[Episode], b: list[Episode]) -> bool:
    if len(a) != len(b):
        return False
    fields = ("observations", "actions", "rewards", "terminations", "truncations")
    return all(
        np.array_equal(getattr(x, f), getattr(y, f)) for x, y in zip(a, b, strict=True) for f in fields
    )
