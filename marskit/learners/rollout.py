"""PPO's on-policy rollout memory and generalised advantage estimation with per-transition discounts."""

from __future__ import annotations

import numpy as np

from marskit.errors import CompatibilityError, ConfigError


def gae(
    reward: np.ndarray,
    value: np.ndarray,
    discount: np.ndarray,
    episode_end: np.ndarray,
    final_value: np.ndarray,
    last_value: float,
    gae_lambda: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Advantages and value targets (Schulman et al. 2016, eq. 16) for one stream of transitions.

    delta_t = r_t + d_t V(s_{t+1}) - V(s_t) and A_t = delta_t + d_t lambda A_{t+1}, where d_t is the
    stored discount (gamma, gamma^k after k executed steps, 0 at termination). Where an episode
    ended after t, V(s_{t+1}) is `final_value[t]` (the value of the truncated episode's last state)
    and the trace is cut; after the last row it is `last_value`.
    """
    n = len(reward)
    end = episode_end.astype(bool)
    next_value = np.append(value[1:], np.float32(last_value)).astype(np.float64)
    next_value[end] = final_value[end]
    delta = reward + discount * next_value - value
    carry = discount * gae_lambda * (~end)
    advantage = np.zeros(n, dtype=np.float64)
    running = 0.0
    for t in range(n - 1, -1, -1):  # n is a few thousand: a Python loop costs about a millisecond
        running = delta[t] + carry[t] * running
        advantage[t] = running
    return advantage.astype(np.float32), (advantage + value).astype(np.float32)


class RolloutBuffer:
    """n_steps consecutive transitions of one environment stream, as preallocated float32 arrays.

    Store the raw (unclipped) Gaussian sample as `raw_action`: the log-probabilities are of it, and
    only the executed copy is clipped to the box.
    """

    def __init__(self, n_steps: int, obs_dim: int, act_dim: int) -> None:
        if n_steps <= 0:
            raise ConfigError(f"rollout n_steps must be positive, got {n_steps}")
        self.n_steps = int(n_steps)
        self.obs = np.zeros((n_steps, obs_dim), dtype=np.float32)
        self.raw_action = np.zeros((n_steps, act_dim), dtype=np.float32)
        self.log_prob = np.zeros(n_steps, dtype=np.float32)
        self.value = np.zeros(n_steps, dtype=np.float32)
        self.reward = np.zeros(n_steps, dtype=np.float32)
        self.discount = np.zeros(n_steps, dtype=np.float32)
        self.episode_end = np.zeros(n_steps, dtype=np.float32)
        self.final_value = np.zeros(n_steps, dtype=np.float32)
        self.size = 0

    def __len__(self) -> int:
        return self.size

    @property
    def full(self) -> bool:
        return self.size == self.n_steps

    def add(
        self,
        obs: np.ndarray,
        raw_action: np.ndarray,
        log_prob: float,
        value: float,
        reward: float,
        discount: float,
        episode_end: bool = False,
        final_value: float = 0.0,
    ) -> None:
        """Append one transition. `episode_end`: the episode stopped after it (terminated or
        truncated); on truncation pass the value of the last state as `final_value`."""
        if self.full:
            raise CompatibilityError(f"rollout already holds {self.n_steps} steps; call update, then clear()")
        t = self.size
        self.obs[t] = obs
        self.raw_action[t] = raw_action
        self.log_prob[t] = log_prob
        self.value[t] = value
        self.reward[t] = reward
        self.discount[t] = discount
        self.episode_end[t] = float(episode_end)
        self.final_value[t] = final_value
        self.size = t + 1

    def clear(self) -> None:
        self.size = 0

    def advantages(self, last_value: float, gae_lambda: float) -> tuple[np.ndarray, np.ndarray]:
        """`gae` over the filled rows; `last_value` is V of the state after the last one."""
        n = self.size
        return gae(
            self.reward[:n],
            self.value[:n],
            self.discount[:n],
            self.episode_end[:n],
            self.final_value[:n],
            last_value,
            gae_lambda,
        )
