"""The structured `mix` collection policy: bounded, seeded, and each family has its shape."""

from __future__ import annotations

import numpy as np
import pytest

from marskit.data.mix import FAMILIES, parse_families, segment
from marskit.data.policies import make_policy
from marskit.envs import make_env
from marskit.errors import DatasetError


def test_mix_plays_bounded_seeded_actions_with_structure() -> None:
    env = make_env("Hopper-v5")
    obs, _ = env.reset(seed=0)
    runs = []
    for _ in range(2):
        policy = make_policy("mix:hold", env, np.random.default_rng(0))
        policy.reset(obs)
        runs.append(np.stack([policy.act(obs) for _ in range(300)]))
    env.close()
    assert np.array_equal(runs[0], runs[1])
    assert np.all(np.abs(runs[0]) <= 1.0)
    changes = (np.diff(runs[0], axis=0) != 0).mean()
    assert changes < 0.2  # held values: a joint changes on few steps (uniform data: every step)


def test_families_have_their_shape_and_unknown_names_fail() -> None:
    rng = np.random.default_rng(1)
    assert set(np.unique(segment("bangbang", 50, 3, rng))) <= {-1.0, 1.0}
    sine = segment("sine", 50, 3, rng)
    assert np.all(np.abs(sine) <= 1.0) and sine.std() > 0.2
    assert parse_families("mix") == FAMILIES
    assert parse_families("mix:sine,hold") == ("sine", "hold")
    with pytest.raises(DatasetError, match="unknown family"):
        parse_families("mix:walk")
