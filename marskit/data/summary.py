"""What `marskit datasets show` and `marskit collect` report about a dataset."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from marskit.data.episodes import Episode
from marskit.data.windows import transition_scale

DEFAULT_INTERVAL = 8  # the paper's c
ETA_BINS = 10


@dataclass(frozen=True)
class DatasetSummary:
    """Sizes, spaces, return statistics and the eta histogram of a dataset's c-step windows."""

    id: str
    episodes: int
    steps: int
    obs_dim: int
    act_dim: int
    return_mean: float
    return_std: float
    return_min: float
    return_max: float
    fingerprint: str
    environment_id: str | None
    interval: int
    eta_counts: tuple[int, ...]  # windows per bin of eta over [0, 1]
    eta_edges: tuple[float, ...]  # ETA_BINS + 1 bin edges
    eta_mean: float


def eta_histogram(
    episodes: Sequence[Episode], interval: int, low: np.ndarray, high: np.ndarray, bins: int = ETA_BINS
) -> tuple[np.ndarray, np.ndarray, float]:
    """Histogram of eta over every `interval`-step window (windows never cross an episode end).

    Computed one episode at a time over a strided view, so memory stays at one episode's windows.
    """
    edges = np.linspace(0.0, 1.0, bins + 1)
    counts = np.zeros(bins, dtype=np.int64)
    total, windows = 0.0, 0
    for episode in episodes:
        if len(episode) < interval:
            continue
        view = sliding_window_view(episode.actions, interval, axis=0)  # (W, act_dim, c)
        eta, _ = transition_scale(view.swapaxes(-1, -2), low, high)
        counts += np.histogram(np.clip(eta, 0.0, 1.0), bins=edges)[0]
        total += float(eta.sum())
        windows += len(eta)
    return counts, edges, total / windows if windows else float("nan")


def summarize(
    dataset_id: str,
    episodes: Sequence[Episode],
    environment: dict,
    fingerprint: str,
    interval: int = DEFAULT_INTERVAL,
) -> DatasetSummary:
    returns = np.array([float(np.sum(e.rewards)) for e in episodes])
    low = np.asarray(environment["action_low"])
    high = np.asarray(environment["action_high"])
    counts, edges, eta_mean = eta_histogram(episodes, interval, low, high)
    return DatasetSummary(
        id=dataset_id,
        episodes=len(episodes),
        steps=int(sum(len(e) for e in episodes)),
        obs_dim=int(environment["obs_dim"]),
        act_dim=int(environment["act_dim"]),
        return_mean=float(returns.mean()),
        return_std=float(returns.std()),
        return_min=float(returns.min()),
        return_max=float(returns.max()),
        fingerprint=fingerprint,
        environment_id=environment.get("id"),
        interval=interval,
        eta_counts=tuple(int(c) for c in counts),
        eta_edges=tuple(float(e) for e in edges),
        eta_mean=eta_mean,
    )
