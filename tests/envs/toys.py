"""Tiny environments whose every number can be checked by hand."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class Integrator(gym.Env):
    """obs = (steps taken, sum of actions); reward = first action component; ends after `horizon`.

    `low` lets a test put zero outside the action bounds.
    """

    def __init__(self, horizon: int = 100, low: float = -1.0, high: float = 1.0, act_dim: int = 2):
        self.action_space = gym.spaces.Box(low, high, (act_dim,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (1 + act_dim,), dtype=np.float64)
        self.horizon = horizon
        self.steps_taken = 0
        self._state = np.zeros(1 + act_dim)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.steps_taken = 0
        self._state = np.zeros(self.observation_space.shape)
        return self._state.copy(), {}

    def step(self, action):
        self.steps_taken += 1
        self._state[0] += 1
        self._state[1:] += action
        terminated = self.steps_taken >= self.horizon
        return self._state.copy(), float(action[0]), terminated, False, {"inner": self.steps_taken}


class DiscreteToy(gym.Env):
    action_space = gym.spaces.Discrete(3)
    observation_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float64)
