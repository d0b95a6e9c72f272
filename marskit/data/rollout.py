"""Stepping one environment with one collection policy into preallocated episode arrays.

This is the hot loop of `marskit collect`: per step it costs one policy call, one `env.step` and
three array writes; nothing is appended or built per step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from marskit.data.episodes import Episode
from marskit.data.policies import CollectionPolicy, episode_block

StepReport = Callable[[int, int], None]
"""Called as `report(steps_done, episodes_done)` after each episode."""


@dataclass(frozen=True)
class Budget:
    """Collect until `steps` steps or `episodes` episodes (exactly one is set)."""

    steps: int | None = None
    episodes: int | None = None


def run_episode(env: gym.Env, policy: CollectionPolicy, observation: np.ndarray, max_steps: int) -> Episode:
    """One episode from `observation`, cut (truncated) after `max_steps` if it has not ended."""
    capacity = min(max_steps, episode_block(env))
    obs_dim, act_dim = observation.shape[0], env.action_space.shape[0]
    observations = np.empty((capacity + 1, obs_dim), dtype=np.float64)
    actions = np.empty((capacity, act_dim), dtype=np.float32)
    rewards = np.empty(capacity, dtype=np.float64)
    observations[0] = observation
    policy.reset(observation)
    step = env.step
    t, terminated, truncated = 0, False, False
    while True:
        if t == capacity:  # only for envs without a time limit: grow geometrically
            capacity = min(2 * capacity, max_steps)
            observations = np.resize(observations, (capacity + 1, obs_dim))
            actions = np.resize(actions, (capacity, act_dim))
            rewards = np.resize(rewards, capacity)
        action = policy.act(observation)
        observation, reward, terminated, truncated, _ = step(action)
        actions[t] = action
        observations[t + 1] = observation
        rewards[t] = reward
        t += 1
        if terminated or truncated or t == max_steps:
            break
    terminations = np.zeros(t, dtype=bool)
    truncations = np.zeros(t, dtype=bool)
    terminations[-1] = bool(terminated)
    truncations[-1] = bool(truncated) or not terminated  # a time limit, or the budget ran out
    return Episode(
        observations[: t + 1].copy(), actions[:t].copy(), rewards[:t].copy(), terminations, truncations
    )


def run_episodes(
    env: gym.Env, policy: CollectionPolicy, budget: Budget, env_seed: int, report: StepReport | None = None
) -> list[Episode]:
    """Episodes until the budget is spent; the first reset is seeded, later ones continue its RNG."""
    episodes: list[Episode] = []
    steps = 0
    while True:
        if budget.episodes is not None and len(episodes) >= budget.episodes:
            break
        remaining = budget.steps - steps if budget.steps is not None else np.iinfo(np.int64).max
        if remaining <= 0:
            break
        observation, _ = env.reset(seed=env_seed if not episodes else None)
        episode = run_episode(env, policy, np.asarray(observation), int(remaining))
        episodes.append(episode)
        steps += len(episode)
        if report is not None:
            report(steps, len(episodes))
    return episodes
