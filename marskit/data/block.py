"""The base of the collection policies that play pre-generated blocks of actions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class BlockPolicy:
    """Plays a pre-generated block of actions; a new block per episode (and when one runs out)."""

    def __init__(self, space: gym.spaces.Box, rng: np.random.Generator, block: int) -> None:
        self.low = space.low.astype(np.float32)
        self.high = space.high.astype(np.float32)
        self.rng = rng
        self.block = block
        self._actions = np.empty((0, space.shape[0]), dtype=np.float32)
        self._t = 0

    def _generate(self, n: int) -> np.ndarray:
        raise NotImplementedError

    def reset(self, observation: np.ndarray) -> None:
        self._actions = np.clip(self._generate(self.block).astype(np.float32), self.low, self.high)
        self._t = 0

    def act(self, observation: np.ndarray) -> np.ndarray:
        if self._t == len(self._actions):
            self.reset(observation)
        action = self._actions[self._t]
        self._t += 1
        return action
