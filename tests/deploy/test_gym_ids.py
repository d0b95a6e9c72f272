"""The gymnasium ids: made by name, specs that serialise and rebuild, vector envs of every id."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import marskit  # noqa: F401  (registers the ids)
from marskit.envs import make_fragmentary
from marskit.envs.registration import IDS

from .helpers import ENV_ID, INTERVAL, SCHEDULE, stored_representation


def kwargs_for(env_id: str, representation: str) -> dict:
    kwargs = {"env_id": ENV_ID, "schedule": SCHEDULE}
    if env_id == "marskit/LatentAction-v0":
        kwargs["representation"] = representation  # a ref: the spec stays JSON
    return kwargs


def test_every_id_makes_an_env_whose_spec_serialises_and_rebuilds() -> None:
    rep = stored_representation()
    for env_id in IDS:
        env = gym.make(f"marskit:{env_id}", **kwargs_for(env_id, rep))
        spec = gym.spec(env_id).from_json(env.spec.to_json())
        assert spec.kwargs == kwargs_for(env_id, rep) and spec.additional_wrappers == ()
        rebuilt = spec.make()
        obs, _ = rebuilt.reset(seed=0)
        _, _, _, _, info = rebuilt.step(rebuilt.action_space.sample())
        assert obs.shape == (11,) and 1 <= info["executed_steps"] <= INTERVAL
        env.close()
        rebuilt.close()


def test_fixed_info_pads_the_variable_info_and_keeps_its_values() -> None:
    plain = make_fragmentary(ENV_ID, "uniform:6")
    padded = gym.make("marskit/Fragmentary-v0", env_id=ENV_ID, schedule="uniform:6")
    plain.reset(seed=3)
    padded.reset(seed=3)
    sequence = np.random.default_rng(0).uniform(-1, 1, (6, 3)).astype(np.float32)
    for _ in range(4):
        *_, a = plain.step(sequence)
        *_, b = padded.step(sequence)
        k = a["executed_steps"]
        assert b["executed_steps"] == k
        assert b["step_rewards"].shape == (6,) and b["observations"].shape == (7, 11)
        assert b["step_mask"].tolist() == [True] * k + [False] * (6 - k)
        np.testing.assert_array_equal(b["step_rewards"][:k], a["step_rewards"])
        np.testing.assert_array_equal(b["observations"][: k + 1], a["observations"])
        np.testing.assert_array_equal(b["executed_actions"][:k], a["executed_actions"])
        assert np.all(b["step_rewards"][k:] == 0.0) and np.isnan(b["observations"][k + 1 :]).all()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_envs_of_every_id_step_with_two_envs(mode: str) -> None:
    rep = stored_representation()
    for env_id in IDS if mode == "sync" else ("marskit/Frameskip-v0", "marskit/LatentAction-v0"):
        envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode, **kwargs_for(env_id, rep))
        envs.reset(seed=0)
        envs.action_space.seed(0)
        executed = []
        for _ in range(12):  # Hopper under random sequences ends within a few decisions: autoresets too
            *_, info = envs.step(envs.action_space.sample())
            executed.append(info["executed_steps"])
            assert info["observations"].shape == (2, INTERVAL + 1, 11)
        envs.close()
        assert np.concatenate(executed).max() >= 1
