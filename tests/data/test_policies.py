"""Collection policies: bounds, colored-noise correlation, the waypoint controller, open-loop sequences."""

from __future__ import annotations

import numpy as np
import pytest

from marskit.data.policies import ColoredNoisePolicy, SequencePolicy, env_kwargs_for, make_policy
from marskit.data.rollout import Budget, run_episodes
from marskit.data.waypoint import MazeGrid
from marskit.envs.make import make_env
from marskit.errors import CompatibilityError, DatasetError


def lag1(x: np.ndarray) -> float:
    x = x - x.mean()
    return float((x[1:] * x[:-1]).sum() / (x * x).sum())


@pytest.fixture(scope="module")
def hopper():
    env = make_env("Hopper-v5")
    yield env
    env.close()


def test_random_actions_are_float32_inside_the_bounds(hopper) -> None:
    policy = make_policy("random", hopper, np.random.default_rng(0))
    policy.reset(np.zeros(11))
    actions = np.array([policy.act(np.zeros(11)) for _ in range(2000)])
    assert actions.dtype == np.float32
    assert actions.min() >= -1 and actions.max() <= 1
    assert abs(actions.mean()) < 0.05 and actions.std() == pytest.approx(1 / np.sqrt(3), abs=0.03)


def test_red_noise_is_far_more_correlated_than_white(hopper) -> None:
    def first_dim(beta: float) -> np.ndarray:
        policy = ColoredNoisePolicy(hopper.action_space, np.random.default_rng(1), 1000, beta)
        policy.reset(np.zeros(11))
        return np.array([policy.act(np.zeros(11)) for _ in range(1000)])[:, 0]

    white, red = lag1(first_dim(0.0)), lag1(first_dim(2.0))
    assert abs(white) < 0.1
    assert red > 0.9
    red_actions = first_dim(2.0)
    assert red_actions.min() >= -1 and red_actions.max() <= 1


def test_colored_noise_is_fresh_each_episode_and_seeded(hopper) -> None:
    policy = make_policy("colored:1", hopper, np.random.default_rng(2))
    policy.reset(np.zeros(11))
    first = np.array([policy.act(np.zeros(11)) for _ in range(50)])
    policy.reset(np.zeros(11))
    second = np.array([policy.act(np.zeros(11)) for _ in range(50)])
    assert not np.array_equal(first, second)
    again = make_policy("colored:1", hopper, np.random.default_rng(2))
    again.reset(np.zeros(11))
    assert np.array_equal(first, np.array([again.act(np.zeros(11)) for _ in range(50)]))


def goals_reached(policy_name: str, env_id: str, steps: int, seed: int) -> int:
    """Successes over `steps` steps of the continuing task (the goal moves after each success)."""
    env = make_env(env_id, **env_kwargs_for("waypoint"))
    policy = make_policy(policy_name, env, np.random.default_rng(seed))
    obs, _ = env.reset(seed=seed)
    policy.reset(obs)
    reached = 0
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        reached += bool(info["success"])
        if terminated or truncated:
            obs, _ = env.reset()
            policy.reset(obs)
    return reached


def test_waypoint_reaches_goals_far_more_often_than_random() -> None:
    waypoint = goals_reached("waypoint", "PointMaze_Medium-v3", 2000, seed=0)
    random = goals_reached("random", "PointMaze_Medium-v3", 2000, seed=0)
    assert waypoint >= 8
    assert waypoint >= 5 * max(random, 1)


def test_maze_paths_use_free_cells_only() -> None:
    env = make_env("PointMaze_UMaze-v3")
    grid = MazeGrid(env.unwrapped.maze)
    path = grid.path((1, 1), (3, 1))
    assert path == [(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (3, 2), (3, 1)]
    assert all(grid.free[cell] for cell in path)
    centre = grid.centre((1, 1))
    assert grid.cell_of(centre) == (1, 1)


def test_waypoint_needs_a_point_maze(hopper) -> None:
    with pytest.raises(CompatibilityError, match="PointMaze"):
        make_policy("waypoint", hopper, np.random.default_rng(0))


class StandIn:
    """A sequence model: returns c = 3 actions that encode the call number."""

    interval = 3

    def __init__(self) -> None:
        self.calls: list[np.ndarray] = []

    def act(self, obs: np.ndarray) -> np.ndarray:
        self.calls.append(np.array(obs))
        k = len(self.calls)
        return np.array([[0.1 * k, -0.5, 2.0], [0.0, 0.0, 0.0], [-0.1 * k, 0.5, -2.0]])


def test_sequences_are_played_open_loop_and_replanned_when_used_up(hopper) -> None:
    model = StandIn()
    policy = SequencePolicy(model, hopper.action_space)
    episodes = run_episodes(hopper, policy, Budget(steps=7), env_seed=0)
    episode = episodes[0]
    actions = episode.actions[:7]
    # one plan per three executed steps, each from the state it was made in
    assert len(model.calls) == (len(actions) + 2) // 3
    for k, state in enumerate(model.calls):
        assert np.array_equal(state, episode.observations[3 * k])
    assert np.allclose(actions[0], [0.1, -0.5, 1.0])  # clipped to the bounds
    assert np.allclose(actions[3], [0.2, -0.5, 1.0])
    assert np.allclose(actions[5], [-0.2, 0.5, -1.0])


def test_sequence_policy_refuses_the_wrong_shape(hopper) -> None:
    class Wrong:
        def act(self, obs: np.ndarray) -> np.ndarray:
            return np.zeros((4, 2))

    policy = SequencePolicy(Wrong(), hopper.action_space)
    with pytest.raises(DatasetError, match=r"expected \(c, 3\)"):
        policy.act(np.zeros(11))
