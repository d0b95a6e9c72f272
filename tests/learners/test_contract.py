"""The contract every learner keeps: finite metrics, bounded actions, determinism, exact resume."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
import torch

from marskit.checkpoint import load_state, save_state
from marskit.errors import CompatibilityError
from marskit.learners import DDPG, PPO, TD3, DDPGConfig, PPOConfig, TD3Config

from .helpers import CPU

OBS_DIM, ACT_DIM = 3, 2


def off_policy_step(learner: Any, data_seed: int) -> dict[str, float]:
    """One update on a batch whose actions come from act(explore=True), so exploration RNG counts."""
    rng = np.random.default_rng(data_seed)
    obs = rng.normal(size=(16, OBS_DIM)).astype(np.float32)
    batch = {
        "obs": torch.from_numpy(obs),
        "action": torch.from_numpy(learner.act(obs, explore=True)),
        "reward": torch.from_numpy(rng.normal(size=16).astype(np.float32)),
        "next_obs": torch.from_numpy(rng.normal(size=(16, OBS_DIM)).astype(np.float32)),
        "discount": torch.from_numpy((0.99 * (rng.random(16) > 0.2)).astype(np.float32)),
    }
    return learner.update(batch)


def ppo_step(learner: PPO, data_seed: int) -> dict[str, float]:
    """Fill a short rollout with sample() on random states (two episode ends), then update."""
    rng = np.random.default_rng(data_seed)
    rollout = learner.make_rollout()
    for t in range(rollout.n_steps):
        obs = rng.normal(size=OBS_DIM).astype(np.float32)
        step = learner.sample(obs)
        end = t in (7, 15)
        rollout.add(obs, step.raw_action, step.log_prob, step.value, rng.normal(), 0.99, end, 0.5)
    return learner.update(rollout, last_value=0.25)


@dataclass(frozen=True)
class Spec:
    name: str
    make: Callable[[int], Any]
    step: Callable[[Any, int], dict[str, float]]

    def __repr__(self) -> str:
        return self.name


SMALL = (32, 32)
SPECS = [
    Spec("td3", lambda s: TD3(OBS_DIM, ACT_DIM, TD3Config(hidden=SMALL), CPU, s), off_policy_step),
    Spec("ddpg", lambda s: DDPG(OBS_DIM, ACT_DIM, DDPGConfig(hidden=SMALL), CPU, s), off_policy_step),
    Spec(
        "ppo",
        lambda s: PPO(
            OBS_DIM, ACT_DIM, PPOConfig(hidden=SMALL, n_steps=24, minibatch_size=8, n_epochs=2),
            CPU, s,
        ),
        ppo_step,
    ),
]  # fmt: skip


def all_tensors(learner: Any) -> list[torch.Tensor]:
    """Every tensor of the learner's state (weights, targets, optimiser moments, RNG states)."""
    out: list[torch.Tensor] = []

    def walk(value: Any) -> None:
        if isinstance(value, torch.Tensor):
            out.append(value)
        elif isinstance(value, dict):
            for v in value.values():
                walk(v)
        elif isinstance(value, list | tuple):
            for v in value:
                walk(v)

    walk(learner.state())
    return out


def assert_same_state(a: Any, b: Any) -> None:
    ta, tb = all_tensors(a), all_tensors(b)
    assert len(ta) == len(tb)
    assert all(torch.equal(x, y) for x, y in zip(ta, tb, strict=True))


OBS = np.random.default_rng(7).normal(size=(5, OBS_DIM)).astype(np.float32)


@pytest.fixture(params=SPECS, ids=repr)
def spec(request: pytest.FixtureRequest) -> Spec:
    return request.param


def test_update_returns_the_same_finite_float_metrics(spec: Spec) -> None:
    learner = spec.make(0)
    first, second = spec.step(learner, 1), spec.step(learner, 2)
    assert first.keys() == second.keys()
    assert all("/" in key for key in first)
    for metrics in (first, second):
        assert all(isinstance(v, float) and math.isfinite(v) for v in metrics.values())


def test_actions_are_bounded_with_the_right_shapes(spec: Spec) -> None:
    learner = spec.make(0)
    far = OBS * 100.0  # saturates the policies so that clipping must hold
    for explore in (False, True):
        single = learner.act(far[0], explore=explore)
        batched = learner.act(far, explore=explore)
        assert single.shape == (ACT_DIM,) and batched.shape == (len(far), ACT_DIM)
        assert single.dtype == np.float32 and batched.dtype == np.float32
        assert np.all(np.abs(batched) <= 1.0) and np.all(np.abs(single) <= 1.0)


def test_wrong_observation_shape_is_refused(spec: Spec) -> None:
    with pytest.raises(CompatibilityError, match="observation of shape"):
        spec.make(0).act(np.zeros(OBS_DIM + 1, dtype=np.float32))


def test_read_only_observations_are_taken_without_warnings(spec: Spec) -> None:
    obs = OBS.copy()
    obs.flags.writeable = False  # as some environments and replay views hand them out
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spec.make(0).act(obs, explore=True)


def test_same_seed_gives_identical_learners(spec: Spec) -> None:
    a, b, other = spec.make(3), spec.make(3), spec.make(4)
    for data_seed in (1, 2, 3):
        assert spec.step(a, data_seed) == spec.step(b, data_seed)
    assert_same_state(a, b)
    assert np.array_equal(a.act(OBS, explore=True), b.act(OBS, explore=True))
    assert not np.array_equal(a.act(OBS), other.act(OBS))


def test_checkpoint_resume_continues_exactly(spec: Spec, tmp_path) -> None:
    learner = spec.make(0)
    for data_seed in (1, 2, 3):  # odd count: TD3's next actor step is still pending
        spec.step(learner, data_seed)
    save_state(tmp_path / "ckpt", learner.state())
    resumed = spec.make(99)  # different initial weights: everything must come from the file
    resumed.load_state(load_state(tmp_path / "ckpt"))

    assert_same_state(learner, resumed)
    assert np.array_equal(learner.act(OBS), resumed.act(OBS))
    assert np.array_equal(learner.act(OBS, explore=True), resumed.act(OBS, explore=True))
    for data_seed in (4, 5):
        assert spec.step(learner, data_seed) == spec.step(resumed, data_seed)
    assert_same_state(learner, resumed)


def test_state_is_a_snapshot_not_a_view(spec: Spec) -> None:
    learner = spec.make(0)
    before = [t.clone() for t in all_tensors(learner)]
    snapshot = learner.state()
    spec.step(learner, 1)
    restored = spec.make(5)
    restored.load_state(snapshot)
    assert all(torch.equal(x, y) for x, y in zip(before, all_tensors(restored), strict=True))


def test_actor_tensors_rebuild_an_actor_that_acts_the_same(spec: Spec) -> None:
    learner = spec.make(0)
    spec.step(learner, 1)
    spec.step(learner, 2)
    actor = type(learner).actor_from_tensors(learner.actor_tensors())
    with torch.no_grad():
        rebuilt = actor(torch.from_numpy(OBS)).numpy()
    assert np.array_equal(rebuilt, learner.act(OBS))


def test_load_state_refuses_a_checkpoint_of_another_shape(spec: Spec) -> None:
    learner = spec.make(0)
    state = learner.state()
    key = "actor"
    state[key] = {k: torch.zeros(1) for k in state[key]}
    with pytest.raises(CompatibilityError, match="checkpoint does not fit"):
        spec.make(0).load_state(state)
