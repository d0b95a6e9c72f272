"""Relabelling stored latent actions after an online representation update (`relabel_factor`)."""

from __future__ import annotations

import numpy as np
import pytest

from marskit.errors import ConfigError
from marskit.finetune.online import OnlineRepresentation
from marskit.learners import ReplayBuffer, off_policy_fields
from marskit.representation import RepresentationConfig, RepresentationTrainer, load_representation
from tests.finetune.helpers import small_config, tiny_representation

C = 8


def _decision_info(rng: np.random.Generator, obs_dim: int, act_dim: int, k: int) -> dict:
    return {
        "observations": rng.normal(size=(k + 1, obs_dim)).astype(np.float32),
        "executed_actions": rng.uniform(-1, 1, (k, act_dim)).astype(np.float32),
    }


def test_relabel_rewrites_only_rows_that_no_longer_decode_to_their_sequence() -> None:
    rep = load_representation(tiny_representation(interval=C))
    trainer = RepresentationTrainer(rep, RepresentationConfig(interval=C, hidden=32), "cpu", seed=0)
    online = OnlineRepresentation(rep, trainer, [], seed=0)
    rng = np.random.default_rng(0)
    capacity = 6
    replay = ReplayBuffer(capacity, off_policy_fields(rep.obs_dim, rep.latent_dim + 1), seed=0)
    decisions = []  # (states, executed actions) per decision, in the order played
    for lengths in ([C, C, C, C, 3], [C, C, C, C]):  # two episodes; the first ends inside a decision
        obs = rng.normal(size=rep.obs_dim).astype(np.float32)
        online.start_episode(obs)
        for k in lengths:
            info = _decision_info(rng, rep.obs_dim, rep.act_dim, k)
            info["observations"][0] = obs
            states, actions = info["observations"], info["executed_actions"]
            if k == C:  # an executed sequence the representation can play: decoded from a latent action
                actions = rep.decode(states[0], rng.uniform(-1, 1, rep.latent_dim + 1).astype(np.float32))
                info["executed_actions"] = actions
            latent = rng.uniform(-1, 1, rep.latent_dim + 1).astype(np.float32)  # stored: another one
            replay.add(obs=obs, action=latent, reward=0.0, next_obs=states[-1], discount=0.99)
            online.record(info)
            decisions.append((states, actions))
            obs = states[-1]
    before = replay.data["action"].copy()

    metrics = online.relabel(replay, factor=1.0)

    after = replay.data["action"]
    np.testing.assert_array_equal(after[:, -1], before[:, -1])  # a_eta stays as played
    first = len(decisions) - capacity  # decisions 0..2 were overwritten in the ring
    expected_changed, candidates, fresh_errors, rows = 0, 0, [], []
    for i in range(first, len(decisions)):
        states, actions = decisions[i]
        row = i % capacity
        if len(actions) < C:  # a cut decision is never a candidate
            np.testing.assert_array_equal(after[row], before[row])
            continue
        candidates += 1
        fresh = rep.encode(actions[None], states[None])[0]
        fresh[-1] = before[row, -1]
        stored_error = float(np.mean((rep.decode(states[0], before[row]) - actions) ** 2))
        fresh_error = float(np.mean((rep.decode(states[0], fresh) - actions) ** 2))
        fresh_errors.append(fresh_error)
        rows.append((row, fresh, stored_error, fresh_error))
    threshold = 1.0 * np.mean(fresh_errors)
    for row, fresh, stored_error, fresh_error in rows:
        if stored_error > threshold and fresh_error < stored_error:
            expected_changed += 1
            np.testing.assert_allclose(after[row], fresh, atol=1e-5)  # batched vs single rows
        else:
            np.testing.assert_array_equal(after[row], before[row])
    assert 0 < expected_changed < candidates  # the setup holds rows of both kinds
    assert metrics["relabelled"] == pytest.approx(expected_changed / candidates)
    assert metrics["fresh_error"] == pytest.approx(np.mean(fresh_errors), rel=1e-5)


def test_relabel_needs_online_updates_and_a_replay_learner() -> None:
    with pytest.raises(ConfigError, match="representation_updates"):
        small_config(relabel_factor=5.0)
    with pytest.raises(ConfigError, match="td3"):
        small_config(algo="ppo", representation_updates=True, relabel_factor=5.0)
    with pytest.raises(ConfigError, match=">= 0"):
        small_config(representation_updates=True, relabel_factor=-1.0)
    assert small_config(representation_updates=True, relabel_factor=5.0).relabel_factor == 5.0
