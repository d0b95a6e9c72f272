"""A tiny learnable environment and small drivers that train the learners on it."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from marskit.learners import PPO, ReplayBuffer, off_policy_fields

GAMMA = 0.99
CPU = torch.device("cpu")


class MoveToTarget(gym.Env):
    """A point in [-1, 1]^2 moved by 0.25 * action toward a random target; reward -distance.

    obs = (position, target). The episode terminates within 0.1 of the target and is truncated
    after `horizon` steps. A random policy drifts and scores about -1 per step; a good one closes
    in within three or four steps.
    """

    def __init__(self, horizon: int = 10) -> None:
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        self.horizon = horizon
        self._pos = np.zeros(2)
        self._target = np.zeros(2)
        self._t = 0

    def _obs(self) -> np.ndarray:
        return np.concatenate([self._pos, self._target]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._pos = self.np_random.uniform(-1.0, 1.0, 2)
        self._target = self.np_random.uniform(-1.0, 1.0, 2)
        self._t = 0
        return self._obs(), {}

    def step(self, action: np.ndarray):
        self._t += 1
        self._pos = np.clip(self._pos + 0.25 * np.clip(action, -1.0, 1.0), -1.0, 1.0)
        distance = float(np.linalg.norm(self._pos - self._target))
        terminated = distance < 0.1
        truncated = self._t >= self.horizon and not terminated
        return self._obs(), -distance, terminated, truncated, {}


def evaluate(act: Callable[[np.ndarray], np.ndarray], episodes: int = 30, seed: int = 1000) -> float:
    """Mean undiscounted return of `act` over `episodes` fixed-seed episodes."""
    env = MoveToTarget()
    total = 0.0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(act(obs))
            total += reward
            done = terminated or truncated
    return total / episodes


def random_return(seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    return evaluate(lambda obs: rng.uniform(-1.0, 1.0, 2).astype(np.float32))


def train_off_policy(learner: Any, steps: int, warmup: int, batch_size: int, seed: int = 0) -> None:
    """The generic off-policy loop: act with exploration, store discount = gamma * (1 - terminated),
    and update once per environment step after `warmup` random steps."""
    env = MoveToTarget()
    buffer = ReplayBuffer(steps, off_policy_fields(4, 2), seed=seed)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    for step in range(steps):
        if step < warmup:
            action = rng.uniform(-1.0, 1.0, 2).astype(np.float32)
        else:
            action = learner.act(obs, explore=True)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        buffer.add(
            obs=obs,
            action=action,
            reward=reward,
            next_obs=next_obs,
            discount=GAMMA * (1.0 - float(terminated)),
        )
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
        if step >= warmup:
            learner.update(buffer.sample(batch_size, CPU))


def train_ppo(learner: PPO, updates: int, seed: int = 0) -> None:
    """Collect `n_steps` with `sample`, bootstrap truncations with `value`, update; repeat."""
    env = MoveToTarget()
    rollout = learner.make_rollout()
    obs, _ = env.reset(seed=seed)
    for _ in range(updates):
        rollout.clear()
        while not rollout.full:
            step = learner.sample(obs)
            next_obs, reward, terminated, truncated, _ = env.step(step.action)
            end = terminated or truncated
            final_value = float(learner.value(next_obs)) if truncated else 0.0
            rollout.add(
                obs, step.raw_action, step.log_prob, step.value, reward,
                GAMMA * (1.0 - float(terminated)), end, final_value,
            )  # fmt: skip
            obs = env.reset()[0] if end else next_obs
        learner.update(rollout, last_value=float(learner.value(obs)))
