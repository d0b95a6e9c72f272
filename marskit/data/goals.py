"""Keeping a goal env's own Dict observations while the policy sees them flat.

A collected PointMaze dataset stores the observations as the env gives them (a Dict of
`observation`, `desired_goal`, `achieved_goal`), as D4RL's and Minari's own maze datasets do, so
Minari rebuilds the env from the stored spec with gymnasium and gymnasium-robotics alone and the
data fits the rebuilt env. marskit flattens them when it reads the dataset (`marskit.data.store`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np

from marskit.data.episodes import Episode
from marskit.envs.make import FlattenGoalObservation


class RecordDictObservations(gym.Wrapper):
    """Below the flattening wrapper: keeps every observation that reset and step return."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        space = env.observation_space
        assert isinstance(space, gym.spaces.Dict)
        self._rows: dict[str, np.ndarray] = {
            key: np.empty((1024, *sub.shape), dtype=sub.dtype) for key, sub in space.spaces.items()
        }
        self._count = 0

    def _keep(self, observation: dict[str, np.ndarray]) -> None:
        if self._count == len(next(iter(self._rows.values()))):  # grow geometrically
            self._rows = {k: np.resize(v, (2 * len(v), *v.shape[1:])) for k, v in self._rows.items()}
        for key, rows in self._rows.items():
            rows[self._count] = observation[key]
        self._count += 1

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self._keep(observation)
        return observation, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        result = self.env.step(action)
        self._keep(result[0])
        return result

    def attach(self, episodes: Sequence[Episode]) -> list[Episode]:
        """Give each episode its T + 1 Dict observations (they were kept in the same order)."""
        attached, start = [], 0
        for episode in episodes:
            stop = start + len(episode) + 1
            rows = {key: values[start:stop].copy() for key, values in self._rows.items()}
            attached.append(replace(episode, dict_observations=rows))
            start = stop
        assert start == self._count, "every kept observation belongs to one episode"
        return attached


def record_dict_observations(env: gym.Env) -> tuple[gym.Env, RecordDictObservations | None]:
    """`env` with a recorder below its flattening wrapper, or `env` itself if it is not a goal env."""
    if not isinstance(env, FlattenGoalObservation):
        return env, None
    recorder = RecordDictObservations(env.env)
    return FlattenGoalObservation(recorder), recorder


def stored_spaces(env: gym.Env) -> tuple[gym.Space, gym.spaces.Box, gym.envs.registration.EnvSpec | None]:
    """The observation space, action space and env spec a dataset of `env` stores: the env's own,
    without marskit's flattening wrapper (so nothing of marskit is needed to rebuild it)."""
    inner = env.env if isinstance(env, FlattenGoalObservation) else env
    action = env.action_space
    assert isinstance(action, gym.spaces.Box)
    return inner.observation_space, action, inner.spec
