"""ReplayBuffer: ring semantics, uniform sampling of filled rows only, in-place fields, exact resume."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marskit.core.checkpoint import load_state, save_state
from marskit.errors import CompatibilityError, ConfigError
from marskit.learners import ReplayBuffer, off_policy_fields

from .helpers import CPU

FIELDS = {"obs": (2,), "window": (3, 2), "reward": ()}


def row(i: int) -> dict[str, np.ndarray | float]:
    return {"obs": np.full(2, i), "window": np.full((3, 2), 10 * i), "reward": float(i)}


def test_ring_overwrites_the_oldest_rows() -> None:
    buffer = ReplayBuffer(5, FIELDS, seed=0)
    for i in range(7):
        buffer.add(**row(i))
    assert len(buffer) == 5 and buffer.position == 2
    assert buffer.data["reward"].tolist() == [5, 6, 2, 3, 4]
    assert buffer.data["window"][1].tolist() == np.full((3, 2), 60).tolist()


def test_add_batch_matches_repeated_add_across_the_wrap() -> None:
    one_by_one, batched = ReplayBuffer(4, FIELDS, seed=0), ReplayBuffer(4, FIELDS, seed=0)
    for i in range(3):
        one_by_one.add(**row(i))
        batched.add(**row(i))
    rows = [row(i) for i in range(3, 9)]  # six rows into a buffer of four: only the last four stay
    for r in rows:
        one_by_one.add(**r)
    batched.add_batch(**{k: np.stack([np.asarray(r[k]) for r in rows]) for k in FIELDS})
    assert (len(batched), batched.position) == (len(one_by_one), one_by_one.position)
    for name in FIELDS:
        assert np.array_equal(batched.data[name], one_by_one.data[name])


def test_sampling_draws_only_filled_rows_and_all_of_them() -> None:
    buffer = ReplayBuffer(100, FIELDS, seed=0)
    for i in (1, 2, 3):
        buffer.add(**row(i))
    batch = buffer.sample(600, CPU)
    assert set(batch["reward"].tolist()) == {1.0, 2.0, 3.0}
    counts = np.bincount(batch["reward"].long().numpy(), minlength=4)[1:]
    assert counts.min() > 150  # uniform: 200 each expected
    # Each sampled row keeps its fields together.
    assert torch.equal(batch["obs"][:, 0], batch["reward"])
    assert torch.equal(batch["window"][:, 2, 1], 10 * batch["reward"])


def test_sample_shapes_and_dtypes() -> None:
    buffer = ReplayBuffer(10, off_policy_fields(4, 2), seed=0)
    buffer.add(obs=np.ones(4), action=np.ones(2), reward=1.0, next_obs=np.ones(4), discount=0.99)
    batch = buffer.sample(8, CPU)
    shapes = {k: tuple(v.shape) for k, v in batch.items()}
    assert shapes == {"obs": (8, 4), "action": (8, 2), "reward": (8,), "next_obs": (8, 4), "discount": (8,)}
    assert all(v.dtype == torch.float32 for v in batch.values())
    assert batch["discount"][0].item() == pytest.approx(0.99)


def test_data_is_writable_in_place() -> None:
    buffer = ReplayBuffer(3, FIELDS, seed=0)
    for i in range(3):
        buffer.add(**row(i))
    buffer.data["obs"][:] *= -1.0  # e.g. re-encoding stored latent actions
    batch = buffer.sample(20, CPU)
    assert torch.equal(batch["obs"][:, 1], -batch["reward"])


def test_state_round_trip_resumes_sampling_and_writing(tmp_path) -> None:
    buffer = ReplayBuffer(6, FIELDS, seed=0)
    for i in range(8):
        buffer.add(**row(i))
    buffer.sample(5, CPU)
    save_state(tmp_path / "replay", {"replay": buffer.state()})
    resumed = ReplayBuffer(6, FIELDS, seed=123)
    resumed.load_state(load_state(tmp_path / "replay")["replay"])
    for i in range(8, 11):
        buffer.add(**row(i))
        resumed.add(**row(i))
    a, b = buffer.sample(32, CPU), resumed.sample(32, CPU)
    assert all(torch.equal(a[k], b[k]) for k in FIELDS)
    assert (len(resumed), resumed.position) == (len(buffer), buffer.position)


def test_state_of_a_partly_filled_buffer_restores_its_size() -> None:
    buffer = ReplayBuffer(10, FIELDS, seed=0)
    for i in range(3):
        buffer.add(**row(i))
    resumed = ReplayBuffer(10, FIELDS, seed=0)
    resumed.load_state(buffer.state())
    assert len(resumed) == 3 and resumed.position == 3
    assert resumed.data["reward"][:3].tolist() == [0, 1, 2]


def test_mismatched_rows_and_checkpoints_are_refused() -> None:
    buffer = ReplayBuffer(4, FIELDS, seed=0)
    with pytest.raises(CompatibilityError, match="missing"):
        buffer.add(obs=np.zeros(2), reward=0.0)
    with pytest.raises(CompatibilityError, match="empty"):
        buffer.sample(1, CPU)
    with pytest.raises(CompatibilityError, match="capacity"):
        ReplayBuffer(5, FIELDS, seed=0).load_state(buffer.state())
    with pytest.raises(ConfigError):
        ReplayBuffer(0, FIELDS, seed=0)
