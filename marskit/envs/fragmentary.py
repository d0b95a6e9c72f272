"""The executor of a fragmentary interaction MDP (FIMDP): one decision, k open-loop steps.

The agent sees s_t and sends u_t = (a_t, ..., a_{t+L-1}) with L = `sequence_length`. The schedule
draws the interval k until the next observation arrives; the executor plays u_t open-loop for k
steps (or fewer when the episode ends) and returns the state at arrival with the summed reward.
"""

from __future__ import annotations

from typing import Any, Literal, SupportsFloat

import gymnasium as gym
import numpy as np

from marskit.envs.make import check_box_actions, make_env
from marskit.envs.schedules import Schedule, parse_schedule
from marskit.errors import CompatibilityError, ConfigError

Exhausted = Literal["hold", "zero"]


class FragmentaryInteraction(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Plays an action sequence open-loop until the next observation arrives.

    When the drawn interval k exceeds `sequence_length` the sequence is used up before the next
    observation: `exhausted="hold"` repeats its last action, `"zero"` sends the zero action clipped
    into the bounds. `info` carries what happened in between (for training only: the agent never
    sees it at decision time): `executed_steps`, `interval`, `step_rewards`, `executed_actions` and
    `observations` (s_t..s_{t+executed_steps}).

    `schedule` may be a spec string ("uniform:10"); the spec is what `env.spec` records, so that
    gymnasium can rebuild the wrapper and serialise its spec. The wrapper re-seeds the schedule on
    `reset(seed=...)`: give each env its own schedule object.

    `fixed_info=True` pads the per-step arrays to the schedule's c_max so that every `info` has the
    same shapes (what gymnasium's vector envs need to stack them): `step_rewards` (c_max,) padded
    with 0.0, `executed_actions` (c_max, act_dim) and `observations` (c_max + 1, obs_dim) padded
    with NaN, and `step_mask` (c_max,) True for the executed steps. `executed_steps` still counts them.
    """

    def __init__(
        self,
        env: gym.Env,
        schedule: Schedule | str,
        sequence_length: int | None = None,
        exhausted: Exhausted = "hold",
        fixed_info: bool = False,
    ) -> None:
        if isinstance(schedule, str):
            schedule = parse_schedule(schedule)
        gym.utils.RecordConstructorArgs.__init__(
            self,
            schedule=schedule.spec,
            sequence_length=sequence_length,
            exhausted=exhausted,
            fixed_info=fixed_info,
        )
        super().__init__(env)
        single = check_box_actions(env)
        obs_space = env.observation_space
        if not isinstance(obs_space, gym.spaces.Box):
            raise CompatibilityError(
                f"the executor needs a Box observation space, got {obs_space}; "
                "create the environment with marskit.envs.make_env to flatten goal observations"
            )
        if exhausted not in ("hold", "zero"):
            raise ConfigError(f"exhausted must be 'hold' or 'zero', got {exhausted!r}")
        length = schedule.c_max if sequence_length is None else sequence_length
        if isinstance(length, bool) or not isinstance(length, int | np.integer) or length < 1:
            raise ConfigError(f"sequence_length must be an integer >= 1, got {sequence_length!r}")
        self.schedule = schedule
        self.sequence_length = int(length)
        self.exhausted: Exhausted = exhausted
        self.fixed_info = bool(fixed_info)
        self.act_dim = int(single.shape[0])
        self.obs_dim = int(np.prod(obs_space.shape))
        self._obs_dtype = obs_space.dtype
        self._low = single.low.astype(np.float32)
        self._high = single.high.astype(np.float32)
        shape = (self.sequence_length, self.act_dim)
        self._shape = shape
        self.action_space = gym.spaces.Box(
            np.broadcast_to(self._low, shape), np.broadcast_to(self._high, shape), dtype=np.float32
        )
        # the action sent once the sequence is used up, for the "zero" rule
        self._zero = np.clip(np.zeros(self.act_dim, np.float32), self._low, self._high)
        self._last_obs: np.ndarray | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Seeds the inner env with `seed` and the schedule with a seed derived from it."""
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self.schedule.seed(schedule_seed(seed))
        self._last_obs = obs
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._last_obs is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        sequence = self._checked(action)
        k = self.schedule.sample()
        planned = self._extend(sequence, k)
        # Python lists and one array conversion at the end: per-step numpy stores cost more
        # than the list appends (the env's returned observations are its own fresh arrays).
        observations = [self._last_obs]
        rewards: list[float] = []
        env_step = self.env.step
        terminated = truncated = False
        info: dict[str, Any] = {}
        for action in planned:
            obs, reward, terminated, truncated, info = env_step(action)
            observations.append(obs)
            rewards.append(float(reward))
            if terminated or truncated:
                break
        executed = len(rewards)
        self._last_obs = observations[-1]
        info = dict(info)
        info["executed_steps"] = executed
        info["interval"] = k
        info["step_rewards"] = np.array(rewards, dtype=np.float64)
        info["executed_actions"] = planned[:executed]
        info["observations"] = np.array(observations, dtype=self._obs_dtype).reshape(
            executed + 1, self.obs_dim
        )
        if self.fixed_info:
            _pad_info(info, self.schedule.c_max)
        return observations[-1], sum(rewards), bool(terminated), bool(truncated), info

    def _checked(self, action: Any) -> np.ndarray:
        """The sequence as float32, refused if malformed (before any physics step), then clipped."""
        sequence = np.asarray(action, dtype=np.float32)
        if sequence.shape != self._shape:
            raise ValueError(
                f"expected an action sequence of shape {self._shape} "
                f"(sequence_length, act_dim), got shape {sequence.shape}"
            )
        if not np.isfinite(sequence).all():
            raise ValueError("the action sequence contains NaN or inf; no step was executed")
        # minimum/maximum is several times cheaper than np.clip on arrays this small
        return np.minimum(np.maximum(sequence, self._low), self._high)

    def _extend(self, sequence: np.ndarray, k: int) -> np.ndarray:
        """The k actions the executor will play: the sequence, then the exhausted rule."""
        length = self.sequence_length
        if k <= length:
            return sequence[:k]
        filler = sequence[-1] if self.exhausted == "hold" else self._zero
        return np.concatenate([sequence, np.broadcast_to(filler, (k - length, self.act_dim))])


def _pad_info(info: dict[str, Any], c_max: int) -> None:
    """Pad the per-step arrays in place to c_max steps (the fill values are in the class docstring)."""
    k = info["executed_steps"]
    info["step_mask"] = np.arange(c_max) < k
    info["step_rewards"] = np.pad(info["step_rewards"], (0, c_max - k))
    for key, rows in (("executed_actions", c_max), ("observations", c_max + 1)):
        value = info[key]
        padded = np.full((rows, value.shape[1]), np.nan, dtype=value.dtype)
        padded[: len(value)] = value
        info[key] = padded


def schedule_seed(seed: int) -> int:
    """A schedule seed derived from the episode seed, independent of the env's own stream."""
    state = np.random.SeedSequence(entropy=seed, spawn_key=(0x5C4ED,)).generate_state(1)
    return int(state[0])


def make_fragmentary(
    env_id: str,
    schedule: str | Schedule,
    *,
    sequence_length: int | None = None,
    exhausted: Exhausted = "hold",
    fixed_info: bool = False,
    **env_kwargs: Any,
) -> FragmentaryInteraction:
    """`make_env(env_id, **env_kwargs)` under an executor; `schedule` may be a spec string."""
    env = make_env(env_id, **env_kwargs)
    return FragmentaryInteraction(env, schedule, sequence_length, exhausted, fixed_info)
