"""The contract every registered learner keeps, through its driver: finite metrics, bounded actions,
determinism, exact resume. It runs over `LEARNERS`, so a new learner is tested by registering it."""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
import torch

from marskit.core.checkpoint import load_state, save_state
from marskit.errors import CompatibilityError
from marskit.learners import LEARNERS, Driver, DriverSettings, LearnerSpec, Transition

from .helpers import CPU

OBS_DIM, ACT_DIM = 3, 2


SMALL = {"hidden": (32, 32), "batch_size": 16, "n_steps": 24, "minibatch_size": 8, "n_epochs": 2}


def small_config(spec: LearnerSpec) -> Any:
    """The learner's config with small networks and batches (only the fields it has)."""
    names = {f.name for f in dataclasses.fields(spec.config)}
    return spec.config(**{k: v for k, v in SMALL.items() if k in names})


def settings(seed: int) -> DriverSettings:
    return DriverSettings(OBS_DIM, ACT_DIM, 0, 1000, 1, replay_seed=seed + 1, warmup_seed=seed + 2)


@dataclass(frozen=True)
class Spec:
    name: str

    def make(self, seed: int) -> Driver:
        spec = LEARNERS[self.name]
        return spec.build(small_config(spec), CPU, seed, settings(seed))

    def __repr__(self) -> str:
        return self.name


def step(driver: Driver, data_seed: int) -> dict[str, float]:
    """Feed the driver decisions from a seeded stream (with episode ends) until it learns once."""
    rng = np.random.default_rng(data_seed)
    for t in range(1000):
        obs = rng.normal(size=OBS_DIM).astype(np.float32)
        action = driver.act(obs, env_steps=t)
        end = t % 8 == 7
        next_obs = rng.normal(size=OBS_DIM).astype(np.float32)
        discount = 0.0 if end else 0.99
        terminated, truncated = end and t % 16 == 15, end and t % 16 == 7
        transition = Transition(obs, action, float(rng.normal()), discount, next_obs, terminated, truncated)
        metrics = driver.observe(transition, env_steps=t)
        if metrics is not None:
            return metrics
    raise AssertionError("the driver never learned")


SPECS = [Spec(name) for name in LEARNERS]


def all_tensors(driver: Driver) -> list[torch.Tensor]:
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

    walk(driver.state())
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
    driver = spec.make(0)
    first, second = step(driver, 1), step(driver, 2)
    assert first.keys() == second.keys()
    assert all("/" in key for key in first)
    for metrics in (first, second):
        assert all(isinstance(v, float) and math.isfinite(v) for v in metrics.values())


def test_actions_are_bounded_with_the_right_shapes(spec: Spec) -> None:
    driver = spec.make(0)
    far = OBS * 100.0  # saturates the policies so that clipping must hold
    for explore in (False, True):
        single = driver.learner.act(far[0], explore=explore)
        batched = driver.learner.act(far, explore=explore)
        assert single.shape == (ACT_DIM,) and batched.shape == (len(far), ACT_DIM)
        assert single.dtype == np.float32 and batched.dtype == np.float32
        assert np.all(np.abs(batched) <= 1.0) and np.all(np.abs(single) <= 1.0)


def test_wrong_observation_shape_is_refused(spec: Spec) -> None:
    with pytest.raises(CompatibilityError, match="observation of shape"):
        spec.make(0).learner.act(np.zeros(OBS_DIM + 1, dtype=np.float32))


def test_read_only_observations_are_taken_without_warnings(spec: Spec) -> None:
    obs = OBS.copy()
    obs.flags.writeable = False  # as some environments and replay views hand them out
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spec.make(0).learner.act(obs, explore=True)


def test_same_seed_gives_identical_learners(spec: Spec) -> None:
    a, b, other = spec.make(3), spec.make(3), spec.make(4)
    for data_seed in (1, 2, 3):
        assert step(a, data_seed) == step(b, data_seed)
    assert_same_state(a, b)
    assert np.array_equal(a.learner.act(OBS, explore=True), b.learner.act(OBS, explore=True))
    assert not np.array_equal(a.learner.act(OBS), other.learner.act(OBS))


def test_checkpoint_resume_continues_exactly(spec: Spec, tmp_path) -> None:
    driver = spec.make(0)
    for data_seed in (1, 2, 3):  # odd count: TD3's next actor step is still pending
        step(driver, data_seed)
    save_state(tmp_path / "ckpt", driver.state())
    resumed = spec.make(99)  # different initial weights: everything must come from the file
    resumed.load_state(load_state(tmp_path / "ckpt"))

    assert_same_state(driver, resumed)
    assert np.array_equal(driver.learner.act(OBS), resumed.learner.act(OBS))
    assert np.array_equal(driver.learner.act(OBS, explore=True), resumed.learner.act(OBS, explore=True))
    for data_seed in (4, 5):
        assert step(driver, data_seed) == step(resumed, data_seed)
    assert_same_state(driver, resumed)


def test_state_is_a_snapshot_not_a_view(spec: Spec) -> None:
    driver = spec.make(0)
    before = [t.clone() for t in all_tensors(driver)]
    snapshot = driver.state()
    step(driver, 1)
    restored = spec.make(5)
    restored.load_state(snapshot)
    assert all(torch.equal(x, y) for x, y in zip(before, all_tensors(restored), strict=True))


def test_actor_tensors_rebuild_an_actor_that_acts_the_same(spec: Spec) -> None:
    driver = spec.make(0)
    step(driver, 1)
    step(driver, 2)
    actor = type(driver.learner).actor_from_tensors(driver.learner.actor_tensors())
    with torch.no_grad():
        rebuilt = actor(torch.from_numpy(OBS)).numpy()
    assert np.array_equal(rebuilt, driver.learner.act(OBS))


def test_load_state_refuses_a_checkpoint_of_another_shape(spec: Spec) -> None:
    driver = spec.make(0)
    state = driver.state()
    state["learner"]["actor"] = {k: torch.zeros(1) for k in state["learner"]["actor"]}
    with pytest.raises(CompatibilityError, match="checkpoint does not fit"):
        spec.make(0).load_state(state)
