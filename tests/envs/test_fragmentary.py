"""The executor against an independent oracle: the raw env stepped by hand with the same actions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from marskit.envs import (
    Constant,
    FragmentaryInteraction,
    Trace,
    make_env,
    make_fragmentary,
    parse_schedule,
    schedule_seed,
)
from marskit.envs.make import register_robotics
from marskit.errors import CompatibilityError, ConfigError

from .toys import DiscreteToy, Integrator


def oracle_decision(raw: gym.Env, sequence: np.ndarray, k: int, s_t: np.ndarray, hold: bool):
    """What the executor must do, written out step by step without its code."""
    low, high = raw.action_space.low, raw.action_space.high
    clipped = np.clip(sequence.astype(np.float32), low, high)
    observations, rewards, actions = [s_t], [], []
    terminated = truncated = False
    for i in range(k):
        if i < len(clipped):
            a = clipped[i]
        else:
            a = clipped[-1] if hold else np.clip(np.zeros_like(clipped[0]), low, high)
        obs, r, terminated, truncated, _ = raw.step(a)
        observations.append(obs)
        rewards.append(r)
        actions.append(a)
        if terminated or truncated:
            break
    return {
        "obs": observations[-1],
        "reward": sum(rewards),
        "terminated": terminated,
        "truncated": truncated,
        "observations": np.array(observations),
        "step_rewards": np.array(rewards),
        "executed_actions": np.array(actions, dtype=np.float32),
    }


@pytest.mark.parametrize(
    ("env_id", "spec", "sequence_length", "exhausted"),
    [
        ("Hopper-v5", "uniform:10", None, "hold"),
        ("Hopper-v5", "bernoulli:0.5:10", 4, "hold"),
        ("Hopper-v5", "uniform:8", 3, "zero"),
        ("PointMaze_UMaze-v3", "uniform:10", 6, "zero"),
    ],
)
def test_matches_raw_env_stepped_by_hand(env_id, spec, sequence_length, exhausted):
    frag = make_fragmentary(env_id, spec, sequence_length=sequence_length, exhausted=exhausted)
    raw = make_env(env_id)
    oracle_schedule = parse_schedule(spec)
    rng = np.random.default_rng(0)
    decisions = episodes = 0
    while decisions < 40:
        seed = 100 + episodes
        obs, _ = frag.reset(seed=seed)
        raw_obs, _ = raw.reset(seed=seed)
        oracle_schedule.seed(schedule_seed(seed))
        assert np.array_equal(obs, raw_obs)
        episodes += 1
        done = False
        while not done and decisions < 40:
            # out-of-bounds values exercise the clipping
            u = rng.uniform(-1.5, 1.5, frag.action_space.shape)
            k = oracle_schedule.sample()
            want = oracle_decision(raw, u, k, raw_obs, hold=exhausted == "hold")
            obs, reward, terminated, truncated, info = frag.step(u)
            assert info["interval"] == k
            assert info["executed_steps"] == len(want["step_rewards"])
            assert np.array_equal(obs, want["obs"])
            assert reward == pytest.approx(want["reward"], rel=1e-12, abs=1e-12)
            assert (terminated, truncated) == (want["terminated"], want["truncated"])
            for key in ("observations", "step_rewards", "executed_actions"):
                assert np.array_equal(info[key], want[key]), key
            assert info["executed_actions"].dtype == np.float32
            assert info["step_rewards"].dtype == np.float64
            raw_obs = want["obs"]
            done = terminated or truncated
            decisions += 1


def test_episode_end_inside_a_sequence():
    frag = FragmentaryInteraction(Integrator(horizon=7), Constant(5))
    frag.reset(seed=0)
    _, _, terminated, _, info = frag.step(np.full((5, 2), 0.5))
    assert not terminated and info["executed_steps"] == 5
    obs, reward, terminated, truncated, info = frag.step(np.full((5, 2), 0.25))
    assert terminated and not truncated
    assert info["interval"] == 5 and info["executed_steps"] == 2
    assert info["step_rewards"].shape == (2,)
    assert info["executed_actions"].shape == (2, 2)
    assert info["observations"].shape == (3, 3)
    assert info["inner"] == 7  # the last inner info is merged
    assert reward == pytest.approx(0.5)
    assert np.allclose(obs, [7, 3.0, 3.0])
    assert frag.env.steps_taken == 7


def test_truncation_inside_a_sequence_on_hopper():
    frag = make_fragmentary("Hopper-v5", "constant:8", max_episode_steps=5)
    frag.reset(seed=0)
    _, _, terminated, truncated, info = frag.step(np.zeros((8, 3)))
    assert truncated and not terminated
    assert (info["interval"], info["executed_steps"]) == (8, 5)
    assert info["observations"].shape == (6, 11)


def test_hopper_termination_mid_sequence_is_seen():
    frag = make_fragmentary("Hopper-v5", "constant:10")
    frag.reset(seed=0)
    rng = np.random.default_rng(1)
    cut = []
    for _ in range(200):
        _, _, terminated, truncated, info = frag.step(rng.uniform(-1, 1, (10, 3)))
        if terminated or truncated:
            cut.append(info["executed_steps"])
            frag.reset()
    assert any(n < 10 for n in cut)


@pytest.mark.parametrize(("exhausted", "filler"), [("hold", [0.9, -0.3]), ("zero", [0.5, 0.5])])
def test_exhausted_rule(exhausted, filler):
    # zero lies outside [0.5, 1]: the "zero" action is clipped into the bounds
    env = Integrator(low=0.5, high=1.0)
    frag = FragmentaryInteraction(env, Trace([5]), sequence_length=2, exhausted=exhausted)
    frag.reset(seed=0)
    u = np.array([[0.7, 0.6], [0.9, -0.3]])
    _, _, _, _, info = frag.step(u)
    actions = info["executed_actions"]
    assert info["executed_steps"] == 5
    assert np.allclose(actions[0], [0.7, 0.6])
    assert np.allclose(actions[1], [0.9, 0.5])  # clipped into the bounds
    assert np.allclose(actions[2:], np.clip(filler, 0.5, 1.0))


def test_same_seed_same_intervals_and_reset_without_seed_continues():
    def run(seed_first: int):
        frag = make_fragmentary("Hopper-v5", "uniform:10")
        frag.reset(seed=seed_first)
        ks, observations, resets = [], [], 0
        for _ in range(30):
            # full torque topples the hopper within a few decisions: several seedless resets
            obs, _, terminated, truncated, info = frag.step(np.ones((10, 3)))
            ks.append(info["interval"])
            observations.append(obs)
            if terminated or truncated:
                frag.reset()
                resets += 1
        return ks, np.array(observations), resets

    ks, obs, resets = run(5)
    ks_again, obs_again, _ = run(5)
    assert ks == ks_again and np.array_equal(obs, obs_again)
    assert run(6)[0] != ks
    assert resets >= 2
    oracle = parse_schedule("uniform:10")
    oracle.seed(schedule_seed(5))
    assert ks == [oracle.sample() for _ in range(30)]


def test_action_space_and_defaults():
    frag = make_fragmentary("Hopper-v5", "bernoulli:0.3:10")
    assert frag.action_space.shape == (10, 3) and frag.action_space.dtype == np.float32
    assert frag.sequence_length == 10 and (frag.obs_dim, frag.act_dim) == (11, 3)
    assert frag.spec is not None and frag.spec.make().action_space == frag.action_space


def test_wrong_shape_names_the_expected_shape():
    frag = make_fragmentary("Hopper-v5", "constant:8")
    frag.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(8, 3\)"):
        frag.step(np.zeros((7, 3)))
    with pytest.raises(ValueError, match=r"\(8, 3\)"):
        frag.step(np.zeros(24))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_actions_are_refused_before_any_step(bad):
    env = Integrator()
    frag = FragmentaryInteraction(env, Constant(3))
    frag.reset(seed=0)
    u = np.zeros((3, 2))
    u[2, 1] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        frag.step(u)
    assert env.steps_taken == 0


def test_step_before_reset():
    frag = FragmentaryInteraction(Integrator(), Constant(2))
    with pytest.raises(gym.error.ResetNeeded):
        frag.step(np.zeros((2, 2)))


def test_refusals_at_construction():
    with pytest.raises(CompatibilityError, match="Box"):
        FragmentaryInteraction(DiscreteToy(), Constant(2))
    register_robotics()
    with pytest.raises(CompatibilityError, match="make_env"):
        FragmentaryInteraction(gym.make("PointMaze_UMaze-v3"), Constant(2))
    with pytest.raises(ConfigError, match="exhausted"):
        FragmentaryInteraction(Integrator(), Constant(2), exhausted="repeat")
    with pytest.raises(ConfigError, match="sequence_length"):
        FragmentaryInteraction(Integrator(), Constant(2), sequence_length=0)
    with pytest.raises(ConfigError, match="sequence_length"):
        FragmentaryInteraction(Integrator(), Constant(2), sequence_length=2.5)
    with pytest.raises(ConfigError, match="accepted forms"):
        make_fragmentary("Hopper-v5", "constant")
