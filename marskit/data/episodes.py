"""The in-memory episode record shared by collection, loading, import and windowing."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Episode:
    """One episode with flat observations: `observations` has one row more than `actions`."""

    observations: np.ndarray  # (T + 1, obs_dim) float, s_0 .. s_T
    actions: np.ndarray  # (T, act_dim) float32
    rewards: np.ndarray  # (T,) float
    terminations: np.ndarray  # (T,) bool
    truncations: np.ndarray  # (T,) bool
    # a goal env's own Dict observations (each (T + 1, ...)), kept by collection for the dataset
    dict_observations: dict[str, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self.actions)
