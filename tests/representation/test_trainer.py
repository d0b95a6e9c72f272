"""`RepresentationTrainer`: learning, determinism, checkpoints, latent bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from marskit.data.windows import make_windows
from marskit.representation import RepresentationTrainer, set_statistics

from .helpers import synthetic_episodes, tiny_config, tiny_representation


def _windows(count: int = 4, length: int = 30):
    return make_windows(synthetic_episodes(count, length), 4, -np.ones(2), np.ones(2))


def _trainer(seed: int = 0, **overrides) -> RepresentationTrainer:
    config = tiny_config(**overrides)
    rep = tiny_representation(config, seed=seed)
    set_statistics(rep, _windows())
    return RepresentationTrainer(rep, config, "cpu", seed=seed)


def test_step_returns_every_term_as_finite_floats() -> None:
    trainer = _trainer()
    metrics = trainer.step(trainer.sample(_windows()))
    assert set(metrics) == {"loss", "reconstruction", "zeta", "kl", "dynamics"}
    assert all(isinstance(v, float) and math.isfinite(v) for v in metrics.values())
    assert trainer.steps == 1


def test_overfits_a_tiny_dataset() -> None:
    """400 steps on 108 windows bring the relative reconstruction error under 0.15."""
    windows = _windows(count=4)
    trainer = _trainer(hidden=64, lr=3e-3, kl_weight=0.001)
    before = trainer.evaluate(windows)["relative_error"]
    for _ in range(400):
        trainer.step(trainer.sample(windows))
    after = trainer.evaluate(windows)
    assert before > 0.5
    assert after["relative_error"] < 0.15, after


def test_same_seed_gives_identical_weights() -> None:
    windows = _windows()
    runs = []
    for _ in range(2):
        trainer = _trainer(seed=3)
        for _ in range(15):
            trainer.step(trainer.sample(windows))
        runs.append(trainer.representation.tensors())
    assert all(torch.equal(runs[0][k], runs[1][k]) for k in runs[0])
    other = _trainer(seed=4)
    other.step(other.sample(windows))
    assert not torch.equal(other.representation.tensors()["enc_mean.weight"], runs[0]["enc_mean.weight"])


def test_state_round_trip_continues_identically() -> None:
    windows = _windows()
    straight = _trainer()
    for _ in range(10):
        straight.step(straight.sample(windows))
    first = _trainer()
    for _ in range(5):
        first.step(first.sample(windows))
    resumed = _trainer(seed=99)  # a different seed: everything must come from the state
    resumed.load_state(first.state())
    for _ in range(5):
        resumed.step(resumed.sample(windows))
    a, b = straight.representation.tensors(), resumed.representation.tensors()
    assert resumed.steps == 10 and all(torch.equal(a[k], b[k]) for k in a)


def test_refresh_bounds_uses_the_percentiles_of_the_encoded_means() -> None:
    windows = _windows()
    trainer = _trainer()
    trainer.refresh_bounds(windows)
    batch = windows.batch(np.arange(len(windows)))
    with torch.no_grad():
        means = trainer.model.encode(
            torch.from_numpy(batch.actions), torch.from_numpy(batch.states), torch.from_numpy(batch.eta)
        )[0].numpy()
    low, high = np.percentile(means, 2, axis=0), np.percentile(means, 98, axis=0)
    model = trainer.model
    assert np.allclose(model.latent_centre.numpy(), (low + high) / 2, atol=1e-5)
    assert np.allclose(model.latent_half_width.numpy(), (high - low) / 2, atol=1e-5)


def test_evaluate_reports_losses_and_relative_error() -> None:
    result = _trainer().evaluate(_windows())
    for key in ("loss", "reconstruction", "kl", "relative_error", "decoded_abs_action"):
        assert math.isfinite(result[key])
    assert result["data_abs_action"] == pytest.approx(
        float(np.abs(_windows().batch(np.arange(len(_windows()))).actions).mean()), rel=1e-5
    )
