"""Small but real artifacts for the deploy tests: a stored sc-VAE and stored policies of every method.

The weights are drawn from a seed instead of trained (training is tested elsewhere); the artifacts
go through the store, its manifests and hashes, and `load_policy` like any other.
"""

from __future__ import annotations

import numpy as np
import torch

from marskit.artifacts import Artifact
from marskit.deploy.sb3 import save_actor_policy
from marskit.envs import describe_spaces, make_env
from marskit.learners.networks import Actor, GaussianActor, cpu_tensors
from marskit.representation import Representation
from marskit.representation.model import ModelConfig

ENV_ID = "Hopper-v5"
OBS_DIM, ACT_DIM = 11, 3
INTERVAL, LATENT_DIM = 4, 3
SCHEDULE = "uniform:4"


def stored_representation(name: str = "rep") -> str:
    """An sc-VAE with non-trivial statistics and latent bounds, saved as `name`."""
    config = ModelConfig(INTERVAL, LATENT_DIM, 32, OBS_DIM, ACT_DIM, True, False, "tanh")
    rep = Representation.create(config, -np.ones(ACT_DIM), np.ones(ACT_DIM), seed=0)
    gen = torch.Generator().manual_seed(1)
    rep.set_bounds(torch.randn(LATENT_DIM, generator=gen), torch.rand(LATENT_DIM, generator=gen) + 0.5)
    rep.model.state_mean.copy_(torch.randn(OBS_DIM, generator=gen))
    rep.model.state_std.copy_(torch.rand(OBS_DIM, generator=gen) + 0.5)
    environment = describe_spaces(make_env(ENV_ID), ENV_ID)
    return rep.save(name, config={}, metrics={}, parents=[], environment=environment).ref


def stored_policy(method: str, representation: str | None = None, gaussian: bool = False) -> Artifact:
    """A policy artifact of `method` with a seeded actor (a PPO-style Gaussian actor if asked)."""
    outputs = {"mars": LATENT_DIM + 1, "advance": INTERVAL * ACT_DIM}.get(method, ACT_DIM)
    kind = GaussianActor if gaussian else Actor
    actor = cpu_tensors(kind(OBS_DIM, outputs, [32, 32], torch.Generator().manual_seed(2)))
    return save_actor_policy(
        actor,
        env_id=ENV_ID,
        name=f"{method}-policy",
        method=method,
        algo="ppo" if gaussian else "td3",
        representation=representation if method == "mars" else None,
        schedule=None if method == "ideal" else SCHEDULE,
    )
