"""c-step training windows and the action transition scale eta (paper Eq. 3).

A window is c consecutive actions u = (a_t .. a_{t+c-1}) of one episode with the states
s_t .. s_{t+c}. Windows are index pairs into the episodes' concatenated arrays, so a 1M-step
dataset is windowed without copying it c times; a batch is gathered on demand.

Episode ends: a window never crosses an episode boundary, so every start t has t + c <= T.
Padding across the end would teach the decoder actions that were never played after those
states; the last c - 1 starts of each episode are dropped instead (their actions still appear in
earlier windows). Episodes shorter than c give no window and are skipped with a warning.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from marskit.data.episodes import Episode
from marskit.errors import DatasetError

log = logging.getLogger(__name__)


def transition_scale(actions: np.ndarray, low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """eta and zeta of action sequences `actions` (..., c, act_dim).

    zeta_d = sum_i |a_{i+1,d} - a_{i,d}| (one value per action dimension);
    eta = mean_d zeta_d / ((c - 1) * B_d) with B_d = high_d - low_d, a scalar in [0, 1].
    A single-step sequence (c = 1) has no transition: eta = 0.
    """
    actions = np.asarray(actions)
    c = actions.shape[-2]
    zeta = np.abs(np.diff(actions, axis=-2)).sum(axis=-2)
    if c < 2:
        return np.zeros(actions.shape[:-2], dtype=np.float32), zeta.astype(np.float32)
    span = (np.asarray(high, dtype=np.float64) - np.asarray(low, dtype=np.float64)) * (c - 1)
    eta = (zeta / span).mean(axis=-1)
    return eta.astype(np.float32), zeta.astype(np.float32)


@dataclass(frozen=True)
class WindowBatch:
    """What the sc-VAE trains on: B windows with their targets."""

    actions: np.ndarray  # (B, c, act_dim)
    states: np.ndarray  # (B, c + 1, obs_dim): s_t .. s_{t+c}
    residual: np.ndarray  # (B, obs_dim): s_{t+c} - s_t
    eta: np.ndarray  # (B,)
    zeta: np.ndarray  # (B, act_dim)


@dataclass(frozen=True)
class Windows:
    """Every c-step window of a set of episodes, as start indices into concatenated arrays."""

    interval: int
    observations: np.ndarray  # (sum of T_e + 1, obs_dim) float32
    actions: np.ndarray  # (sum of T_e, act_dim) float32
    obs_starts: np.ndarray  # (W,) int64: index of s_t in `observations`
    act_starts: np.ndarray  # (W,) int64: index of a_t in `actions`
    episode: np.ndarray  # (W,) int64: which episode each window comes from
    low: np.ndarray  # (act_dim,) action bounds, for eta
    high: np.ndarray

    def __len__(self) -> int:
        return len(self.act_starts)

    def batch(self, indices: np.ndarray) -> WindowBatch:
        c = self.interval
        steps = np.arange(c)
        actions = self.actions[self.act_starts[indices, None] + steps]
        states = self.observations[self.obs_starts[indices, None] + np.arange(c + 1)]
        eta, zeta = transition_scale(actions, self.low, self.high)
        return WindowBatch(actions, states, states[:, -1] - states[:, 0], eta, zeta)

    def subset(self, mask: np.ndarray) -> Windows:
        return Windows(
            self.interval,
            self.observations,
            self.actions,
            self.obs_starts[mask],
            self.act_starts[mask],
            self.episode[mask],
            self.low,
            self.high,
        )

    def split(self, val_fraction: float, seed: int) -> tuple[Windows, Windows]:
        """Train/validation split by whole episodes, so overlapping windows never leak across."""
        episodes = np.unique(self.episode)
        rng = np.random.default_rng(seed)
        n_val = round(len(episodes) * val_fraction)
        if val_fraction > 0 and len(episodes) >= 2:
            n_val = min(max(n_val, 1), len(episodes) - 1)
            val = np.isin(self.episode, rng.permutation(episodes)[:n_val])
        else:  # one episode: split its windows instead
            val = rng.random(len(self)) < val_fraction
        return self.subset(~val), self.subset(val)


def make_windows(
    episodes: Sequence[Episode],
    interval: int,
    low: np.ndarray,
    high: np.ndarray,
    stride: int = 1,
) -> Windows:
    """Index every window of `interval` actions (every `stride`-th start) in `episodes`."""
    if interval < 1 or stride < 1:
        raise DatasetError(f"interval and stride must be at least 1, got {interval} and {stride}")
    obs_parts, act_parts, obs_starts, act_starts, owners = [], [], [], [], []
    obs_offset = act_offset = skipped = 0
    for index, episode in enumerate(episodes):
        check_finite(episode, index)
        length = len(episode)
        if length >= interval:
            starts = np.arange(0, length - interval + 1, stride, dtype=np.int64)
            obs_starts.append(obs_offset + starts)
            act_starts.append(act_offset + starts)
            owners.append(np.full(len(starts), index, dtype=np.int64))
        else:
            skipped += 1
        obs_parts.append(np.asarray(episode.observations, dtype=np.float32))
        act_parts.append(np.asarray(episode.actions, dtype=np.float32))
        obs_offset += length + 1
        act_offset += length
    if skipped:
        log.warning(
            "skipped %d of %d episodes shorter than the interval %d", skipped, len(episodes), interval
        )
    if not act_starts:
        longest = max((len(e) for e in episodes), default=0)
        raise DatasetError(
            f"no window of {interval} steps fits: the longest of {len(episodes)} episodes has "
            f"{longest} steps; use a shorter --interval or a dataset with longer episodes"
        )
    return Windows(
        interval,
        np.concatenate(obs_parts),
        np.concatenate(act_parts),
        np.concatenate(obs_starts),
        np.concatenate(act_starts),
        np.concatenate(owners),
        np.asarray(low, dtype=np.float32),
        np.asarray(high, dtype=np.float32),
    )


def check_finite(episode: Episode, index: int) -> None:
    for field in ("observations", "actions", "rewards"):
        values = np.asarray(getattr(episode, field))
        if not np.all(np.isfinite(values)):
            raise DatasetError(f"episode {index} has NaN or inf in its {field}; clean the dataset first")
    if len(episode.observations) != len(episode.actions) + 1:
        raise DatasetError(
            f"episode {index} has {len(episode.observations)} observations for {len(episode.actions)} "
            "actions; expected one observation more than actions"
        )
