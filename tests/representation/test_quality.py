"""Quality numbers: a trained representation must score better than an untrained one, and the numbers
must agree with an independent NumPy computation from the decoded actions."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from marskit.data.windows import make_windows, transition_scale
from marskit.representation import load_representation, pretrain_episodes
from marskit.representation.families import reference_sequences, simulate_families
from marskit.representation.quality import LATENTS, quality_from_windows, relative_error

from .helpers import PARENT, synthetic_environment, synthetic_episodes, tiny_config

ENV = synthetic_environment()


def _pretrained(steps: int, name: str = "q", **overrides):
    config = tiny_config(steps=steps, eval_interval=50, checkpoint_interval=50, **overrides)
    episodes = synthetic_episodes(count=12, length=40)
    artifact = pretrain_episodes(episodes, ENV, [PARENT], config, name=f"{name}{steps}", device="cpu")
    windows = make_windows(episodes, config.interval, -np.ones(2), np.ones(2))
    return load_representation(artifact.ref), windows, artifact


@pytest.mark.slow
def test_an_untrained_representation_scores_worse_than_a_trained_one() -> None:
    trained, windows, artifact = _pretrained(100, lr=3e-3, val_fraction=0.0)  # all 12 episodes fit
    untrained, _, _ = _pretrained(0)
    good, poor = quality_from_windows(trained, windows), quality_from_windows(untrained, windows)
    assert good.reconstruction["data"] < 0.5 < 0.9 < poor.reconstruction["data"]
    assert good.reach.spread > 2 * poor.reach.spread
    assert abs(good.reach.decoded_abs_action - good.reach.data_abs_action) < abs(
        poor.reach.decoded_abs_action - poor.reach.data_abs_action
    )
    metrics = artifact.manifest["metrics"]  # pretraining records the headline numbers
    assert metrics["quality/rel_error_data"] < 0.5
    assert {"quality/reach_abs_action", "quality/eta_range"} <= set(metrics)


def test_the_numbers_match_a_numpy_computation() -> None:
    rep, windows, _ = _pretrained(100, lr=3e-3)
    quality = quality_from_windows(rep, windows, seed=3)
    rng = np.random.default_rng(3)  # the same draws as quality_from_windows
    probe = np.sort(rng.choice(len(windows), size=min(128, len(windows)), replace=False))
    held = np.sort(rng.choice(len(windows), size=min(4096, len(windows)), replace=False))
    states = windows.batch(probe).states[:, 0]
    latents = np.random.default_rng(3).uniform(-1, 1, (len(states) * LATENTS, 4)).astype(np.float32)
    decoded = rep.decode(np.repeat(states, LATENTS, 0), latents)
    assert quality.reach.decoded_abs_action == pytest.approx(np.abs(decoded).mean(), rel=1e-5)
    assert quality.reach.decoded_strong_share == pytest.approx((np.abs(decoded) > 0.8).mean())
    spread = decoded.reshape(len(states), LATENTS, -1).std(axis=1).mean()
    assert quality.reach.spread == pytest.approx(spread, rel=1e-5)
    batch = windows.batch(held)
    assert quality.reach.data_abs_action == pytest.approx(np.abs(batch.actions).mean(), rel=1e-5)
    projected = rep.decode(batch.states[:, 0], rep.encode(batch.actions, batch.states))
    u = batch.actions.reshape(len(held), -1).astype(np.float64)
    expected = np.square(projected.reshape(len(held), -1) - u).sum() / np.square(u - u.mean(0)).sum()
    assert quality.reconstruction["data"] == pytest.approx(expected, rel=1e-4)
    assert quality.eta.data_eta_percentiles["p50"] == pytest.approx(np.percentile(batch.eta, 50))
    assert relative_error(u, u) == 0.0


def test_reference_families_have_their_shape_and_play_in_the_env() -> None:
    rng = np.random.default_rng(0)
    constant = reference_sequences("constant", 5, 8, 3, rng)
    assert np.all(constant == constant[:, :1])
    bangbang = reference_sequences("bangbang", 5, 8, 3, rng)
    assert set(np.unique(bangbang)) <= {-1.0, 1.0}
    eta, _ = transition_scale(constant, -np.ones(3), np.ones(3))
    assert np.all(eta == 0)
    found = simulate_families("Hopper-v5", 4, -np.ones(3), np.ones(3), n=6, seed=0)
    assert set(found) == {"constant", "bangbang", "sine"}
    actions, states = found["sine"]
    assert actions.shape[1:] == (4, 3) and states.shape[1:] == (5, 11)


@pytest.mark.slow
def test_inspect_reports_json_for_a_pretrained_representation() -> None:
    from marskit.data.collect import collect
    from marskit_cli.main import app

    collect("Hopper-v5", "random", steps=400, episodes=None, seed=0, dataset_id="test/hopper-q-v0")
    runner = CliRunner()
    tiny = ["--interval", "4", "--latent-dim", "3", "--hidden", "32", "--steps", "20", "--name", "hq"]
    result = runner.invoke(app, ["pretrain", "test/hopper-q-v0", *tiny])
    assert result.exit_code == 0, result.output
    assert "reach: decoded |a|" in result.output
    result = runner.invoke(app, ["inspect", "hq", "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert set(report["reconstruction"]) == {"data", "constant", "bangbang", "sine"}
    assert len(report["eta"]["decoded_eta"]) == 11
    assert report["extra"]["dataset"] == "test/hopper-q-v0"
    listed = runner.invoke(app, ["artifacts", "list"])
    assert f"{report['reach']['decoded_abs_action']:.2f}" in listed.output


@pytest.mark.slow
def test_the_eta_steering_term_widens_the_eta_response() -> None:
    # on this tiny data the term needs a large weight to dominate (seeds 0-2: 10-75x the plain range)
    plain, windows, _ = _pretrained(300, lr=3e-3)
    steered, _, _ = _pretrained(300, "steered", lr=3e-3, eta_weight=1000.0)
    flat, wide = quality_from_windows(plain, windows).eta, quality_from_windows(steered, windows).eta
    assert wide.range > 5 * flat.range
    assert wide.decoded_eta[-1] > wide.decoded_eta[0]
