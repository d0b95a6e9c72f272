"""Schedules against their definitions: distributions, order, seeding, specs and refusals."""

from __future__ import annotations

import numpy as np
import pytest

from marskit.envs import (
    BernoulliLoss,
    Constant,
    Trace,
    UniformRandom,
    parse_schedule,
)
from marskit.errors import ConfigError

N = 20_000


def draw(schedule, n: int = N) -> np.ndarray:
    return np.array([schedule.sample() for _ in range(n)])


def test_constant_always_returns_c():
    schedule = Constant(8)
    assert schedule.c_max == 8
    assert set(draw(schedule, 100)) == {8}


def test_uniform_matches_its_definition():
    schedule = UniformRandom(10)
    schedule.seed(1)
    ks = draw(schedule)
    assert schedule.c_max == 10
    assert ks.min() == 1 and ks.max() == 10
    std = np.sqrt((10**2 - 1) / 12)  # discrete uniform on 1..10
    assert abs(ks.mean() - 5.5) < 4 * std / np.sqrt(N)
    freq = np.bincount(ks, minlength=11)[1:] / N
    assert np.all(np.abs(freq - 0.1) < 4 * np.sqrt(0.1 * 0.9 / N))


@pytest.mark.parametrize(("p", "c_max"), [(0.3, 10), (0.6, 5)])
def test_bernoulli_loss_is_a_capped_geometric(p, c_max):
    schedule = BernoulliLoss(p, c_max)
    schedule.seed(2)
    ks = draw(schedule)
    j = np.arange(1, c_max + 1)
    pmf = p ** (j - 1) * (1 - p)
    pmf[-1] = p ** (c_max - 1)  # every loss after the cap lands on c_max
    assert np.isclose(pmf.sum(), 1.0)
    mean = (1 - p**c_max) / (1 - p)  # E[min(G, c)] = sum_{j<c} P(G > j)
    assert np.isclose((j * pmf).sum(), mean)
    std = np.sqrt((j**2 * pmf).sum() - mean**2)
    assert abs(ks.mean() - mean) < 4 * std / np.sqrt(N)
    freq = np.bincount(ks, minlength=c_max + 1)[1:] / N
    assert np.all(np.abs(freq - pmf) < 4 * np.sqrt(pmf * (1 - pmf) / N) + 1e-9)


def test_bernoulli_without_loss_observes_every_step():
    assert set(draw(BernoulliLoss(0.0, 10), 500)) == {1}


def test_trace_replays_in_order_and_loops():
    schedule = Trace([3, 1, 2])
    assert schedule.c_max == 3
    assert draw(schedule, 7).tolist() == [3, 1, 2, 3, 1, 2, 3]
    schedule.seed(123)  # seeding rewinds
    assert draw(schedule, 2).tolist() == [3, 1]


def test_trace_from_file_accepts_mixed_separators(tmp_path):
    path = tmp_path / "trace.txt"
    path.write_text("3, 1\n2  4,\n\n5\n")
    schedule = Trace.from_file(path)
    assert schedule.intervals == [3, 1, 2, 4, 5]
    assert schedule.c_max == 5
    assert schedule.spec == f"trace:{path}"
    again = parse_schedule(schedule.spec)
    assert draw(again, 6).tolist() == [3, 1, 2, 4, 5, 3]


@pytest.mark.parametrize("cls_args", [(UniformRandom, (10,)), (BernoulliLoss, (0.4, 10))])
def test_same_seed_same_intervals(cls_args):
    cls, args = cls_args
    a, b = cls(*args), cls(*args)
    a.seed(7)
    b.seed(7)
    first = draw(a, 3000)  # longer than one sampling block
    assert np.array_equal(first, draw(b, 3000))
    a.seed(7)
    assert np.array_equal(first, draw(a, 3000))
    a.seed(8)
    assert not np.array_equal(first, draw(a, 3000))
    a.seed(None)  # fresh entropy is allowed when asked for
    assert 1 <= a.sample() <= 10


@pytest.mark.parametrize(
    ("spec", "cls", "c_max"),
    [
        ("constant:8", Constant, 8),
        ("uniform:10", UniformRandom, 10),
        ("bernoulli:0.3:10", BernoulliLoss, 10),
        ("trace:3,5,2", Trace, 5),
    ],
)
def test_parse_round_trips_the_spec(spec, cls, c_max):
    schedule = parse_schedule(spec)
    assert isinstance(schedule, cls)
    assert schedule.c_max == c_max
    assert schedule.spec == spec
    assert parse_schedule(f"  {spec} ").spec == spec


@pytest.mark.parametrize(
    "spec",
    [
        "",
        "constant",
        "constant:",
        "constant:x",
        "constant:2.5",
        "constant:0",
        "constant:8:2",
        "uniform:-1",
        "uniform:10:3",
        "bernoulli:0.3",
        "bernoulli:1.0:10",
        "bernoulli:-0.1:5",
        "bernoulli:0.3:0",
        "gauss:3",
        "trace:",
        "trace:/no/such/file",
        "trace:3,0,2",
    ],
)
def test_malformed_specs_list_the_accepted_forms(spec):
    with pytest.raises(ConfigError, match="accepted forms: constant:C, uniform:C_MAX"):
        parse_schedule(spec)


def test_bad_trace_file_content(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("3 x 2")
    with pytest.raises(ConfigError, match="integers"):
        Trace.from_file(path)
    path.write_text("  \n")
    with pytest.raises(ConfigError, match="at least one"):
        Trace.from_file(path)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Constant(0),
        lambda: Constant(True),
        lambda: UniformRandom(0),
        lambda: BernoulliLoss(1.0, 5),
        lambda: BernoulliLoss(0.5, 0),
        lambda: Trace([]),
        lambda: Trace([2, 1.5]),
    ],
)
def test_constructors_validate(make):
    with pytest.raises(ConfigError):
        make()
