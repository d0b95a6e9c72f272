"""Correlated exploration noise: the AR(1) process it promises, and an exact resume through it."""

from __future__ import annotations

import numpy as np
import pytest

from marskit.core.checkpoint import load_state, save_state
from marskit.errors import ConfigError
from marskit.learners import DDPG, TD3, DDPGConfig, TD3Config

from .helpers import CPU


@pytest.mark.parametrize(("cls", "config_cls"), [(TD3, TD3Config), (DDPG, DDPGConfig)])
def test_correlated_noise_has_the_stated_correlation_and_std(cls, config_cls) -> None:
    learner = cls(3, 2, config_cls(hidden=(8,), exploration_noise=0.05, exploration_correlation=0.9), CPU, 0)
    obs = np.zeros(3, dtype=np.float32)  # the untrained actor stays far from the bounds: no clipping
    noise = np.stack([learner.act(obs, explore=True) for _ in range(20_000)]) - learner.act(obs)
    lag1 = np.corrcoef(noise[1:, 0], noise[:-1, 0])[0, 1]
    assert lag1 == pytest.approx(0.9, abs=0.02)
    assert noise.std(axis=0) == pytest.approx([0.05, 0.05], rel=0.1)
    independent = cls(3, 2, config_cls(hidden=(8,), exploration_noise=0.05), CPU, 0)
    plain = np.stack([independent.act(obs, explore=True) for _ in range(5_000)])[:, 0]
    assert abs(np.corrcoef(plain[1:], plain[:-1])[0, 1]) < 0.05


def test_correlated_noise_resumes_exactly(tmp_path) -> None:
    config = TD3Config(hidden=(8,), exploration_correlation=0.8)
    learner = TD3(3, 2, config, CPU, 0)
    obs = np.linspace(-1, 1, 3).astype(np.float32)
    for _ in range(5):
        learner.act(obs, explore=True)
    save_state(tmp_path / "ckpt", learner.state())
    resumed = TD3(3, 2, config, CPU, 7)
    resumed.load_state(load_state(tmp_path / "ckpt"))
    for _ in range(3):
        assert np.array_equal(learner.act(obs, explore=True), resumed.act(obs, explore=True))


def test_a_correlation_outside_zero_one_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"exploration_correlation must be in \[0, 1\)"):
        TD3Config(exploration_correlation=1.0)
