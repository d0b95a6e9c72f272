"""Every adapter is a well-formed gymnasium env on both benchmark families, and SB3 trains on it."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from marskit.envs import AdvanceDecisionEnv, FrameskipEnv, LatentActionEnv, make_fragmentary

from .test_adapters import decoder_for

ENV_IDS = ["Hopper-v5", "PointMaze_UMaze-v3"]
ADAPTERS = {
    "executor": lambda frag: frag,
    "frameskip": FrameskipEnv,
    "advance": AdvanceDecisionEnv,
    "latent": lambda frag: LatentActionEnv(frag, decoder_for(frag)),
}


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("adapter", ADAPTERS)
def test_check_env(env_id, adapter):
    env = ADAPTERS[adapter](make_fragmentary(env_id, "uniform:10"))
    with warnings.catch_warnings():
        # the checker warns that the env is wrapped and that observations are unbounded
        warnings.simplefilter("ignore", UserWarning)
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("adapter", ["frameskip", "advance", "latent"])
def test_stable_baselines3_trains_on_it(env_id, adapter):
    sb3 = pytest.importorskip("stable_baselines3")
    env = ADAPTERS[adapter](make_fragmentary(env_id, "uniform:5"))
    model = sb3.TD3(
        "MlpPolicy",
        env,
        learning_starts=50,
        batch_size=32,
        train_freq=4,
        policy_kwargs={"net_arch": [32, 32]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=200)
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)
    _, reward, *_ = env.step(action)
    assert np.isfinite(reward)
