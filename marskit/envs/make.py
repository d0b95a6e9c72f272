"""Creating environments by id, with one observation rule that the env and dataset code share.

Dict observations (gymnasium-robotics goal environments such as PointMaze) are flattened as
`concatenate([observation, desired_goal])`: the agent's own state, then the goal it must reach.
`achieved_goal` is dropped because it is part of `observation` in these environments.
"""

from __future__ import annotations

import contextlib
import difflib
import io
import warnings
from typing import Any

import gymnasium as gym
import numpy as np

from marskit.errors import CompatibilityError, ConfigError, MissingExtraError

_registered = False
# ids of gymnasium-robotics envs, which need the maze extra
_ROBOTICS_PREFIXES = (
    "PointMaze",
    "AntMaze",
    "Fetch",
    "HandManipulate",
    "HandReach",
    "Adroit",
    "FrankaKitchen",
)


def register_robotics() -> bool:
    """Register gymnasium-robotics environments once (quietly: its import warns about Adroit).

    False if gymnasium-robotics (the maze extra) is not installed.
    """
    global _registered
    if not _registered:
        # its import prints a notice about Adroit rewards to stderr, unrelated to marskit's envs
        with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
            warnings.simplefilter("ignore")
            try:
                import gymnasium_robotics
            except ImportError:
                return False

        gym.register_envs(gymnasium_robotics)
        _registered = True
    return True


def flatten_observation(observation: Any) -> np.ndarray:
    """The shared flattening rule: a Box observation as is, a goal Dict as observation ++ goal."""
    if isinstance(observation, dict):
        parts = [observation["observation"], observation["desired_goal"]]
        return np.concatenate(parts).astype(np.float64)
    return np.asarray(observation, dtype=np.float64)


class FlattenGoalObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Applies `flatten_observation` to a goal-conditioned Dict observation space."""

    def __init__(self, env: gym.Env) -> None:
        # recorded so that `env.spec.make()` (used by gymnasium's checker) can rebuild the stack
        gym.utils.RecordConstructorArgs.__init__(self)
        super().__init__(env)
        space = env.observation_space
        assert isinstance(space, gym.spaces.Dict)
        parts = [space["observation"], space["desired_goal"]]
        low = np.concatenate([p.low for p in parts]).astype(np.float64)
        high = np.concatenate([p.high for p in parts]).astype(np.float64)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float64)

    def observation(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        return flatten_observation(observation)


def make_env(env_id: str, **kwargs: Any) -> gym.Env:
    """`gym.make(env_id)` with a flat Box observation and a Box action space, or a clear error."""
    if not register_robotics() and env_id.startswith(_ROBOTICS_PREFIXES):
        raise MissingExtraError(f'{env_id} is a gymnasium-robotics env: pip install "marskit[maze]"')
    try:
        env = gym.make(env_id, **kwargs)
    except gym.error.Error as exc:
        close = difflib.get_close_matches(env_id, list(gym.registry), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise ConfigError(f"unknown environment {env_id!r} ({exc}){hint}") from None
    space = env.observation_space
    if isinstance(space, gym.spaces.Dict):
        if not {"observation", "desired_goal"} <= set(space.spaces):
            need = "'observation' and 'desired_goal'"
            raise CompatibilityError(f"{env_id}: Dict observations need {need}")
        env = FlattenGoalObservation(env)
    elif not isinstance(space, gym.spaces.Box):
        raise CompatibilityError(f"{env_id}: observation space {space} is not a Box or a goal Dict")
    check_box_actions(env, env_id)
    return env


def check_box_actions(env: gym.Env, env_id: str = "environment") -> gym.spaces.Box:
    space = env.action_space
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise CompatibilityError(f"{env_id}: MARS needs a 1-D Box action space, got {space}")
    if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
        raise CompatibilityError(f"{env_id}: the action space must be bounded, got {space}")
    return space


def describe_spaces(env: gym.Env, env_id: str) -> dict[str, Any]:
    """The environment entry of a manifest: id, observation size, action size and bounds."""
    action = env.action_space
    return {
        "id": env_id,
        "obs_dim": int(np.prod(env.observation_space.shape)),
        "act_dim": int(action.shape[0]),
        "action_low": np.asarray(action.low, dtype=float).tolist(),
        "action_high": np.asarray(action.high, dtype=float).tolist(),
    }
