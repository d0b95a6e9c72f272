"""Refitting the actor after a representation update keeps the sequences it plays."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marskit.errors import ConfigError
from marskit.finetune import finetune
from marskit.latent_updates import played_sequences, refit_actor
from marskit.learners.networks import Actor
from tests.finetune.helpers import small_config, tiny_representation
from tests.representation.helpers import tiny_representation as bare_representation


def test_decode_tensor_matches_decode_and_carries_gradients() -> None:
    rep = bare_representation()
    gen = torch.Generator().manual_seed(0)
    states = torch.randn(16, rep.obs_dim, generator=gen)
    latent = (torch.rand(16, rep.latent_dim + 1, generator=gen) * 2 - 1).requires_grad_(True)
    decoded = rep.decode_tensor(states, latent)
    assert torch.allclose(decoded.detach(), rep.decode(states, latent.detach()))
    decoded.sum().backward()
    assert latent.grad is not None and latent.grad.abs().sum() > 0


def test_refit_brings_back_the_sequences_the_actor_played_before_the_update() -> None:
    rep = bare_representation()
    with torch.no_grad():  # an untrained decoder hardly responds to its latent; make it respond
        rep.model.dec_latent.weight.mul_(10.0)
    actor = Actor(rep.obs_dim, rep.latent_dim + 1, (32, 32), torch.Generator().manual_seed(1))
    states = torch.randn(512, rep.obs_dim, generator=torch.Generator().manual_seed(2))
    targets = played_sequences(rep, actor, states)
    # an update refreshes the latent bounds: the same latent action now decodes to another sequence
    model = rep.model
    rep.set_bounds(model.latent_centre + 0.5 * model.latent_half_width, 1.25 * model.latent_half_width)
    decoder = {k: v.clone() for k, v in rep.model.state_dict().items()}

    result = refit_actor(rep, actor, states, targets, steps=300, rng=np.random.default_rng(0))

    after = torch.nn.functional.mse_loss(played_sequences(rep, actor, states), targets).item()
    assert result["actor_drift"] > 1e-3
    assert after < 0.1 * result["actor_drift"]
    assert result["actor_refit_loss"] == pytest.approx(after)  # measured on all states, like the drift
    assert all(torch.equal(v, rep.model.state_dict()[k]) for k, v in decoder.items()), "decoder untouched"
    assert all(p.requires_grad for p in rep.model.parameters()), "the decoder stays trainable"


def test_finetune_logs_the_drift_and_the_refit() -> None:
    ref = tiny_representation()
    config = small_config(representation_updates=True, actor_refit_steps=30)
    result = finetune(ref, config, name="refit", device="cpu")
    rows = result.run.read_log("representation")
    assert rows and all(float(r["actor_drift"]) > 0 and float(r["actor_refit_loss"]) >= 0 for r in rows)


def test_refit_is_refused_for_ppo_whose_actor_is_stochastic() -> None:
    with pytest.raises(ConfigError, match="actor_refit_steps needs a deterministic actor"):
        small_config(algo="ppo", representation_updates=True, actor_refit_steps=10)
