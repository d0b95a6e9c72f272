"""Import a legacy D4RL HDF5 file (observations, actions, rewards, terminals, timeouts) into Minari.

Episodes end at terminals and timeouts. The final observation of an episode is
`next_observations[i]` where the file has them, else the following row; a trailing segment
that never ended becomes a truncated episode. D4RL maze2d files keep the goal in `infos/goal`;
when the environment's flat observation is the file's plus the goal, it is appended (the same
observation ++ desired_goal rule as `make_env`).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import gymnasium as gym
import h5py
import numpy as np

from marskit.artifacts.hashing import folder_fingerprint
from marskit.data import ids
from marskit.data.episodes import Episode
from marskit.data.summary import DatasetSummary, summarize
from marskit.data.writer import write_dataset
from marskit.envs.make import describe_spaces, make_env
from marskit.errors import DatasetError

log = logging.getLogger(__name__)
REQUIRED = ("observations", "actions", "rewards", "terminals", "timeouts")


def read_d4rl(file: Path) -> dict[str, np.ndarray]:
    """The arrays of a D4RL file, or a DatasetError for a missing, truncated or corrupt one."""
    try:
        with h5py.File(file, "r") as handle:
            missing = [k for k in REQUIRED if k not in handle]
            if missing:
                raise DatasetError(f"{file} is not a D4RL dataset: missing {', '.join(missing)}")
            names = [*REQUIRED, "next_observations", "infos/goal"]
            data = {k: np.asarray(handle[k][()]) for k in names if k in handle}
    except DatasetError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DatasetError(f"cannot read {file} as HDF5 ({first}); it is truncated or corrupt") from None
    for key, array in data.items():
        if array.ndim == 0:
            raise DatasetError(f"{file}: '{key}' is a single value, not an array with one row per step")
        if not (np.issubdtype(array.dtype, np.number) or array.dtype == np.bool_):
            raise DatasetError(
                f"{file}: '{key}' holds {array.dtype} values, not numbers; D4RL files store float "
                "observations and actions: convert the file first"
            )
    lengths = {k: len(v) for k, v in data.items()}
    if len(set(lengths.values())) != 1:
        raise DatasetError(f"{file}: the arrays have different lengths {lengths}")
    if not data["rewards"].size:
        raise DatasetError(f"{file} holds no steps (its arrays have 0 rows); import a file with data")
    return data


def _with_goal(data: dict[str, np.ndarray], obs_dim: int | None) -> dict[str, np.ndarray]:
    goal = data.get("infos/goal")
    width = data["observations"].reshape(len(data["observations"]), -1).shape[1]
    if goal is None or obs_dim is None or width == obs_dim:
        return data
    goal = goal.reshape(len(goal), -1)
    if width + goal.shape[1] != obs_dim:
        return data
    out = dict(data)
    for key in ("observations", "next_observations"):
        if key in data:
            out[key] = np.concatenate([data[key].reshape(len(goal), -1), goal], axis=1)
    return out


def split_episodes(data: dict[str, np.ndarray]) -> list[Episode]:
    """Cut the flat arrays into episodes at terminals and timeouts."""
    n = len(data["rewards"])
    obs = data["observations"].reshape(n, -1).astype(np.float64)
    next_obs = data.get("next_observations")
    terminals = data["terminals"].reshape(n).astype(bool)
    ends = np.flatnonzero(terminals | data["timeouts"].reshape(n).astype(bool))
    if len(ends) == 0 or ends[-1] != n - 1:
        ends = np.append(ends, n - 1)  # the trailing unfinished segment
    episodes, start = [], 0
    for end in ends:
        last = int(end)
        if next_obs is not None:
            final = next_obs[last].reshape(-1)
        elif last + 1 < n:
            final = obs[last + 1]
        else:  # no row after the file's last step: drop that step, keep the observation
            final, last = obs[last], last - 1
        if last >= start:
            steps = slice(start, last + 1)
            term = terminals[steps].copy()
            trunc = np.zeros_like(term)
            if not term[-1]:
                trunc[-1] = True
            episodes.append(
                Episode(
                    np.concatenate([obs[steps], final[None].astype(np.float64)]),
                    data["actions"].reshape(n, -1)[steps].astype(np.float32),
                    data["rewards"].reshape(n)[steps].astype(np.float64),
                    term,
                    trunc,
                )
            )
        start = int(end) + 1
    return episodes


def _spaces(env: gym.Env | None, episodes: list[Episode]) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    if env is not None:
        return env.observation_space, env.action_space  # type: ignore[return-value]
    obs_dim = episodes[0].observations.shape[1]
    actions = np.concatenate([e.actions for e in episodes])
    bound = max(1.0, float(np.abs(actions).max()))  # legacy files do not record bounds
    return (
        gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float64),
        gym.spaces.Box(-bound, bound, (actions.shape[1],), np.float32),
    )


def import_d4rl(
    file: str | Path,
    env_id: str | None,
    dataset_id: str,
    description: str | None = None,
    clip_actions: bool = False,
) -> DatasetSummary:
    """Write the D4RL file `file` as the new Minari dataset `dataset_id` (env `env_id`, may be None).

    Actions outside the environment's bounds are refused unless `clip_actions`; the clipping is
    then recorded in the dataset's metadata (`clipped_actions`, `clipped_steps`).
    """
    file = Path(file)
    ids.require_free(dataset_id)
    if not file.is_file():
        raise DatasetError(f"{file} does not exist")
    env = make_env(env_id) if env_id else None
    obs_dim = int(np.prod(env.observation_space.shape)) if env is not None else None
    episodes = split_episodes(_with_goal(read_d4rl(file), obs_dim))
    if not episodes:
        raise DatasetError(f"{file} holds no complete step")
    observation_space, action_space = _spaces(env, episodes)
    _check_fits(episodes, observation_space, action_space, file)
    clipped = _clip_actions(episodes, action_space, file, clip_actions)
    folder = write_dataset(
        dataset_id,
        episodes,
        env=env,
        observation_space=observation_space,
        action_space=action_space,
        algorithm_name="d4rl-import",
        description=description or f"imported from the D4RL file {file.name}",
        extra_metadata={"imported_from": file.name, **clipped},
    )
    environment: dict[str, Any]
    if env is not None:
        environment = describe_spaces(env, env_id or "")
        env.close()
    else:
        environment = {
            "id": None,
            "obs_dim": observation_space.shape[0],
            "act_dim": action_space.shape[0],
            "action_low": action_space.low.tolist(),
            "action_high": action_space.high.tolist(),
        }
    return summarize(dataset_id, episodes, environment, folder_fingerprint(folder))


def _check_fits(
    episodes: list[Episode], observation_space: gym.spaces.Box, action_space: gym.spaces.Box, file: Path
) -> None:
    obs_dim, act_dim = episodes[0].observations.shape[1], episodes[0].actions.shape[1]
    if (obs_dim,) != observation_space.shape or (act_dim,) != action_space.shape:
        raise DatasetError(
            f"{file}: observations/actions of size {obs_dim}/{act_dim} do not fit the environment's "
            f"{observation_space.shape[0]}/{action_space.shape[0]}; pass the matching --env"
        )
    for index, episode in enumerate(episodes):
        if not (
            np.all(np.isfinite(episode.observations))
            and np.all(np.isfinite(episode.actions))
            and np.all(np.isfinite(episode.rewards))
        ):
            raise DatasetError(f"{file}: episode {index} has NaN or inf; clean the file first")


def _clip_actions(
    episodes: list[Episode], action_space: gym.spaces.Box, file: Path, clip: bool
) -> dict[str, int]:
    """Refuse out-of-bounds actions, or clip them in place and say how many (for the metadata)."""
    low, high = action_space.low, action_space.high
    outside = [(e.actions < low - 1e-6) | (e.actions > high + 1e-6) for e in episodes]
    values = int(sum(o.sum() for o in outside))
    if not values:
        return {}
    steps = int(sum(o.any(axis=1).sum() for o in outside))
    if not clip:
        raise DatasetError(
            f"{file}: {values} action values in {steps} steps lie outside the action bounds "
            f"[{low.min():g}, {high.max():g}]; pass --clip-actions to clip them (recorded in the metadata)"
        )
    for episode in episodes:
        np.clip(episode.actions, low, high, out=episode.actions)
    log.warning("%s: clipped %d action values in %d steps to the action bounds", file, values, steps)
    return {"clipped_actions": values, "clipped_steps": steps}
