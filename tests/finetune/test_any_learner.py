"""Any gymnasium learner trains in a real MARS latent space through LatentActionEnv."""

from __future__ import annotations

import numpy as np
from gymnasium.utils.env_checker import check_env
from stable_baselines3 import TD3

from marskit import LatentActionEnv, load_representation
from marskit.envs import make_fragmentary
from tests.finetune.helpers import tiny_representation


def test_stable_baselines3_td3_through_latent_action_env() -> None:
    representation = load_representation(tiny_representation())
    env = LatentActionEnv(make_fragmentary("Hopper-v5", "constant:8"), representation)
    check_env(env, skip_render_check=True)
    model = TD3(
        "MlpPolicy",
        env,
        learning_starts=50,
        train_freq=1,
        seed=0,
        verbose=0,
        policy_kwargs={"net_arch": [32, 32]},
    )
    model.learn(total_timesteps=150)
    obs, _ = env.reset(seed=3)
    latent, _ = model.predict(obs, deterministic=True)
    assert latent.shape == (representation.latent_dim + 1,)
    sequence = representation.decode(obs, latent)
    assert sequence.shape == (8, 3)
    assert np.all(np.abs(sequence) <= 1.0)
    _, _, _, _, info = env.step(latent)
    np.testing.assert_allclose(info["action_sequence"], sequence, rtol=1e-6)
