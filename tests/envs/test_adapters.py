"""Adapters: each maps its action box onto the executor's sequence exactly, and refuses misfits."""

from __future__ import annotations

import numpy as np
import pytest

from marskit.envs import (
    AdvanceDecisionEnv,
    Decoder,
    FragmentaryInteraction,
    FrameskipEnv,
    LatentActionEnv,
    make_env,
    make_fragmentary,
)
from marskit.errors import CompatibilityError

from .toys import Integrator


class LinearTanhDecoder:
    """A stand-in representation: a fixed random linear map of [latent, state] through tanh."""

    def __init__(self, interval: int, latent_dim: int, obs_dim: int, act_dim: int, seed: int = 0):
        self.interval = interval
        self.latent_dim = latent_dim
        self.obs_dim = obs_dim
        self.act_dim = act_dim
        rng = np.random.default_rng(seed)
        self.weight = rng.normal(0, 0.5, (interval * act_dim, latent_dim + 1 + obs_dim))

    def decode(self, state: np.ndarray, latent_action: np.ndarray) -> np.ndarray:
        x = np.concatenate([latent_action, np.asarray(state, dtype=np.float64)])
        return np.tanh(self.weight @ x).reshape(self.interval, self.act_dim)


def decoder_for(frag: FragmentaryInteraction, latent_dim: int = 4) -> LinearTanhDecoder:
    return LinearTanhDecoder(frag.sequence_length, latent_dim, frag.obs_dim, frag.act_dim)


def test_stand_in_satisfies_the_protocol():
    assert isinstance(LinearTanhDecoder(8, 4, 11, 3), Decoder)


def test_frameskip_repeats_one_action():
    frag = FragmentaryInteraction(Integrator(), "uniform:6", sequence_length=4)
    env = FrameskipEnv(frag)
    assert env.action_space.shape == (2,) and env.action_space.dtype == np.float32
    env.reset(seed=0)
    for _ in range(10):
        _, _, _, _, info = env.step(np.array([0.3, 2.0]))
        expected = np.tile(np.float32([0.3, 1.0]), (info["executed_steps"], 1))
        assert np.array_equal(info["executed_actions"], expected)
    with pytest.raises(ValueError, match=r"\(2,\)"):
        env.step(np.zeros((4, 2)))


def test_advance_decision_reshapes_row_by_row():
    frag = FragmentaryInteraction(Integrator(), "constant:3")
    env = AdvanceDecisionEnv(frag)
    assert env.action_space.shape == (6,)
    env.reset(seed=0)
    flat = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    obs, reward, _, _, info = env.step(flat)
    assert np.allclose(info["executed_actions"], [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]])
    assert np.allclose(obs, [3, 0.9, 1.2]) and reward == pytest.approx(0.9)
    with pytest.raises(ValueError, match=r"\(6,\)"):
        env.step(np.zeros((3, 2)))


@pytest.mark.parametrize("env_id", ["Hopper-v5", "PointMaze_UMaze-v3"])
def test_latent_decodes_with_the_current_observation(env_id):
    frag = make_fragmentary(env_id, "uniform:8")
    decoder = decoder_for(frag)
    env = LatentActionEnv(frag, decoder)
    assert env.action_space.shape == (5,)
    assert (env.action_space.low == -1).all() and (env.action_space.high == 1).all()
    raw = make_env(env_id)
    obs, _ = env.reset(seed=3)
    raw_obs, _ = raw.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(15):
        latent = rng.uniform(-1, 1, 5).astype(np.float32)
        sequence = decoder.decode(raw_obs, latent).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(latent)
        total = 0.0
        for a in sequence[: info["interval"]]:
            raw_obs, r, raw_term, raw_trunc, _ = raw.step(a)
            total += r
            if raw_term or raw_trunc:
                break
        assert np.array_equal(obs, raw_obs) and reward == pytest.approx(total, rel=1e-12)
        assert np.array_equal(info["action_sequence"], sequence)
        assert np.array_equal(info["latent_action"], latent)
        if terminated or truncated:
            obs, _ = env.reset(seed=4)
            raw_obs, _ = raw.reset(seed=4)


def test_latent_refuses_bad_actions():
    frag = FragmentaryInteraction(Integrator(), "constant:3")
    env = LatentActionEnv(frag, decoder_for(frag, latent_dim=2))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([0.0, np.nan, 0.0]))
    assert frag.env.steps_taken == 0


@pytest.mark.parametrize(
    ("field", "value", "ours"),
    [("interval", 6, "8"), ("obs_dim", 12, "11"), ("act_dim", 2, "3")],
)
def test_latent_refuses_a_mismatched_representation(field, value, ours):
    frag = make_fragmentary("Hopper-v5", "constant:8")
    decoder = decoder_for(frag)
    setattr(decoder, field, value)
    with pytest.raises(CompatibilityError, match=rf"{field} is {value} but .* is {ours}"):
        LatentActionEnv(frag, decoder)


def test_adapters_refuse_what_they_cannot_use():
    frag = FragmentaryInteraction(Integrator(), "constant:3")
    with pytest.raises(CompatibilityError, match="decode"):
        LatentActionEnv(frag, object())
    with pytest.raises(CompatibilityError, match="FragmentaryInteraction"):
        FrameskipEnv(Integrator())
    with pytest.raises(CompatibilityError, match="FragmentaryInteraction"):
        LatentActionEnv(make_env("Hopper-v5"), LinearTanhDecoder(8, 4, 11, 3))
