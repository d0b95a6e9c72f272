"""An SB3 model trained in LatentActionEnv becomes a marskit policy artifact that acts, evaluates, exports."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC, TD3
from typer.testing import CliRunner

from marskit import ArtifactStore, LatentActionEnv, load_policy, load_representation
from marskit.deploy.export import export_policy
from marskit.deploy.sb3 import from_sb3
from marskit.envs import FrameskipEnv, make_fragmentary
from marskit.errors import CompatibilityError
from marskit_cli.main import app

from .helpers import ENV_ID, SCHEDULE, stored_representation


@pytest.mark.slow
def test_sb3_td3_in_latent_env_saves_as_a_policy_that_acts_like_it(tmp_path: Path) -> None:
    rep_ref = stored_representation()
    rep = load_representation(rep_ref)
    env = LatentActionEnv(make_fragmentary(ENV_ID, SCHEDULE), rep)
    kwargs = {"net_arch": [32, 32]}
    model = TD3(
        "MlpPolicy", env, learning_starts=50, train_freq=4, batch_size=32, seed=0, policy_kwargs=kwargs
    )
    model.learn(total_timesteps=200)
    artifact = from_sb3(model, env_id=ENV_ID, schedule=SCHEDULE, representation=rep_ref, name="sb3-td3")
    assert [p["ref"] for p in artifact.manifest["parents"]] == [rep_ref]
    assert ArtifactStore().lineage(artifact.ref)[1]["ref"] == rep_ref
    obs = np.random.default_rng(1).normal(size=(8, 11)).astype(np.float32)
    latent, _ = model.predict(obs, deterministic=True)
    policy = load_policy(artifact.ref)
    np.testing.assert_allclose(policy.act(obs), rep.decode(obs, latent), atol=1e-6)
    exported = export_policy(artifact.ref, "torchscript", tmp_path / "td3.pt")
    module = torch.jit.load(str(exported.path))
    np.testing.assert_allclose(module(torch.as_tensor(obs)).numpy(), policy.act(obs), atol=1e-5)
    result = CliRunner().invoke(app, ["evaluate", artifact.ref, "--episodes", "1"])
    assert result.exit_code == 0, result.output


def test_sac_and_frameskip_convert_and_ppo_is_refused() -> None:
    env = FrameskipEnv(make_fragmentary(ENV_ID, SCHEDULE))
    sac = SAC("MlpPolicy", env, seed=0, policy_kwargs={"net_arch": [16, 16]})
    artifact = from_sb3(sac, env_id=ENV_ID, schedule=SCHEDULE, method="frameskip", name="sb3-sac")
    obs = np.random.default_rng(2).normal(size=(5, 11)).astype(np.float32)
    action, _ = sac.predict(obs, deterministic=True)  # already mapped onto the env's box by SB3
    sequences = load_policy(artifact.ref).act(obs)
    assert sequences.shape == (5, 4, 3)
    np.testing.assert_allclose(sequences, np.repeat(action[:, None], 4, axis=1), atol=1e-6)
    with pytest.raises(CompatibilityError, match="deterministic actor"):
        from_sb3(
            PPO("MlpPolicy", env, n_steps=8), env_id=ENV_ID, schedule=SCHEDULE, method="frameskip", name="x"
        )
    with pytest.raises(CompatibilityError, match="maps 11 -> 3"):
        from_sb3(sac, env_id=ENV_ID, schedule=SCHEDULE, method="advance", name="x")
