"""Small datasets for the representation tests: synthetic episodes and random-policy Hopper."""

from __future__ import annotations

from typing import Any

import numpy as np

from marskit.data.episodes import Episode
from marskit.representation import ModelConfig, Representation, RepresentationConfig

PARENT = {"type": "dataset", "id": "synthetic", "fingerprint": "0" * 64}


def synthetic_environment(obs_dim: int = 4, act_dim: int = 2) -> dict[str, Any]:
    return {
        "id": "Synthetic-v0",
        "obs_dim": obs_dim,
        "act_dim": act_dim,
        "action_low": [-1.0] * act_dim,
        "action_high": [1.0] * act_dim,
    }


def synthetic_episodes(
    count: int = 8, length: int = 30, obs_dim: int = 4, act_dim: int = 2, seed: int = 0
) -> list[Episode]:
    """Smooth random actions driving a linear system, so states depend on the actions."""
    rng = np.random.default_rng(seed)
    mix = rng.normal(size=(act_dim, obs_dim)) * 0.3
    episodes = []
    for _ in range(count):
        actions = np.clip(np.cumsum(rng.normal(0, 0.3, (length, act_dim)), 0), -1, 1)
        states = np.zeros((length + 1, obs_dim))
        states[0] = rng.normal(size=obs_dim)
        for t in range(length):
            states[t + 1] = 0.9 * states[t] + actions[t] @ mix
        episodes.append(
            Episode(
                states,
                actions.astype(np.float32),
                np.zeros(length),
                np.zeros(length, dtype=bool),
                np.zeros(length, dtype=bool),
            )
        )
    return episodes


def hopper_episodes(steps: int = 600, seed: int = 0) -> tuple[list[Episode], dict[str, Any]]:
    """Uniform-random Hopper-v5 episodes (the kind of data MARS pretrains on)."""
    from marskit.envs.make import describe_spaces, make_env

    env = make_env("Hopper-v5")
    rng = np.random.default_rng(seed)
    episodes: list[Episode] = []
    obs, _ = env.reset(seed=seed)
    rows: dict[str, list[Any]] = {"o": [obs], "a": [], "r": [], "t": [], "u": []}
    for _ in range(steps):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, _ = env.step(action)
        for key, value in zip("oartu", (obs, action, reward, terminated, truncated), strict=True):
            rows[key].append(value)
        if terminated or truncated:
            episodes.append(Episode(*(np.array(rows[k]) for k in "oartu")))
            obs, _ = env.reset()
            rows = {"o": [obs], "a": [], "r": [], "t": [], "u": []}
    environment = describe_spaces(env, "Hopper-v5")
    env.close()
    return episodes, environment


def tiny_config(**overrides: Any) -> RepresentationConfig:
    values: dict[str, Any] = {
        "interval": 4,
        "latent_dim": 3,
        "hidden": 32,
        "steps": 40,
        "batch_size": 32,
        "eval_interval": 10,
        "checkpoint_interval": 20,
    }
    values.update(overrides)
    return RepresentationConfig(**values)


def tiny_representation(
    config: RepresentationConfig | None = None, obs_dim: int = 4, act_dim: int = 2, seed: int = 0
) -> Representation:
    config = config or tiny_config()
    shape = ModelConfig(
        config.interval,
        config.latent_dim,
        config.hidden,
        obs_dim,
        act_dim,
        config.use_scale,
        config.use_dynamics,
        config.action_head,
    )
    return Representation.create(shape, -np.ones(act_dim), np.ones(act_dim), seed)
