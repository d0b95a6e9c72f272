"""Opening Minari datasets as flat episodes, by id in Minari's store or by folder path.

Goal-Dict observations (PointMaze, the D4RL maze datasets) are flattened with the rule of
`marskit.envs.make.flatten_observation`: observation ++ desired_goal.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from minari.dataset.minari_storage import MinariStorage

from marskit.artifacts.hashing import folder_fingerprint
from marskit.data import ids
from marskit.data.episodes import Episode
from marskit.data.summary import DEFAULT_INTERVAL, DatasetSummary, summarize
from marskit.data.windows import check_finite
from marskit.errors import DatasetError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LoadedDataset:
    """A dataset's episodes (flat float observations, float32 actions) and what describes it."""

    id: str
    episodes: list[Episode]
    environment: dict[str, Any]  # as marskit.envs.make.describe_spaces; "id" may be None
    fingerprint: str  # sha256 over the dataset folder's files
    path: Path
    metadata: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def parent(self) -> dict[str, str]:
        """The lineage entry an artifact trained on this dataset records."""
        return {"type": "dataset", "id": self.id, "fingerprint": self.fingerprint}

    @property
    def steps(self) -> int:
        return sum(len(e) for e in self.episodes)


def list_datasets() -> list[str]:
    """Ids of the datasets in Minari's local store, sorted."""
    root = ids.store_root()
    found = [p.parent.parent.relative_to(root).as_posix() for p in root.rglob("data/metadata.json")]
    return sorted(i for i in found if not any(part.startswith(".") for part in i.split("/")))


def resolve(dataset: str | Path) -> Path:
    """The `data/` folder of a dataset given by id or path, or a DatasetError listing the local ids."""
    if isinstance(dataset, str) and ids.exists(dataset):
        return ids.dataset_folder(dataset) / "data"
    path = Path(dataset).expanduser()
    if path.is_dir():
        for candidate in (path / "data", path):
            if (candidate / "metadata.json").is_file():
                return candidate
        raise DatasetError(f"{path} is not a Minari dataset folder (no data/metadata.json in it)")
    if path.is_file():
        hint = "; import a D4RL file with `marskit datasets import-d4rl`" if path.suffix == ".hdf5" else ""
        raise DatasetError(f"{path} is a file, not a dataset id or a Minari dataset folder{hint}")
    local = ", ".join(list_datasets()) or "none"
    raise DatasetError(
        f"unknown dataset {str(dataset)!r}: not in the Minari store ({ids.store_root()}) and not a "
        f"folder; local datasets: {local}"
    )


def flatten_observations(observations: Any, space: gym.Space, where: str) -> np.ndarray:
    """(T+1, obs_dim) float observations: a Box as is, a goal Dict as observation ++ desired_goal."""
    if isinstance(space, gym.spaces.Dict) and isinstance(observations, dict):
        if not {"observation", "desired_goal"} <= set(observations):
            raise DatasetError(f"{where}: Dict observations need 'observation' and 'desired_goal'")
        parts = [np.asarray(observations[k], dtype=np.float64) for k in ("observation", "desired_goal")]
        return np.concatenate([p.reshape(len(p), -1) for p in parts], axis=-1)
    if isinstance(space, gym.spaces.Box):
        array = np.asarray(observations)
        return array.reshape(len(array), -1).astype(np.float64, copy=False)
    raise DatasetError(f"{where}: observation space {space} is neither a Box nor a goal Dict")


def _flat_obs_dim(space: gym.Space) -> int:
    if isinstance(space, gym.spaces.Dict):
        return sum(int(np.prod(space[k].shape)) for k in ("observation", "desired_goal"))
    return int(np.prod(space.shape))


def _environment(metadata: dict[str, Any], storage: MinariStorage) -> dict[str, Any]:
    action = storage.action_space
    if not isinstance(action, gym.spaces.Box) or len(action.shape) != 1:
        raise DatasetError(f"the action space {action} is not a 1-D Box; MARS needs continuous actions")
    spec = metadata.get("env_spec")
    env_id = json.loads(spec).get("id") if isinstance(spec, str) else None
    return {
        "id": env_id,
        "obs_dim": _flat_obs_dim(storage.observation_space),
        "act_dim": int(action.shape[0]),
        "action_low": np.asarray(action.low, dtype=float).tolist(),
        "action_high": np.asarray(action.high, dtype=float).tolist(),
    }


def _read_episodes(storage: MinariStorage, name: str) -> list[Episode]:
    episodes = []
    for index, raw in enumerate(storage.get_episodes(range(storage.total_episodes))):
        where = f"{name} episode {index}"
        episode = Episode(
            observations=flatten_observations(raw["observations"], storage.observation_space, where),
            actions=np.asarray(raw["actions"], dtype=np.float32).reshape(len(raw["actions"]), -1),
            rewards=np.asarray(raw["rewards"], dtype=np.float64),
            terminations=np.asarray(raw["terminations"], dtype=bool),
            truncations=np.asarray(raw["truncations"], dtype=bool),
        )
        try:
            check_finite(episode, index)
        except DatasetError as exc:
            raise DatasetError(f"{name}: {exc}") from None
        episodes.append(episode)
    return episodes


def open_dataset(dataset: str | Path) -> LoadedDataset:
    """Load every episode of a dataset given by Minari id or by the path of its folder."""
    data = resolve(dataset)
    name = str(dataset)
    try:
        metadata = MinariStorage.read_raw_metadata(data)
        storage = MinariStorage.read(data)
        environment = _environment(metadata, storage)
        episodes = _read_episodes(storage, name)
    except DatasetError:
        raise
    except Exception as exc:  # h5py/json/Minari errors of a damaged file: one line, not a traceback
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DatasetError(
            f"dataset {name} at {data} cannot be read ({first}); the file is truncated or corrupt: "
            "collect, import or download it again"
        ) from None
    if not episodes or not any(len(e) for e in episodes):
        raise DatasetError(f"dataset {name} is empty (no steps); collect it again")
    return LoadedDataset(
        id=str(metadata.get("dataset_id", name)),
        episodes=episodes,
        environment=environment,
        fingerprint=folder_fingerprint(data.parent),
        path=data.parent,
        metadata={k: v for k, v in metadata.items() if k not in ("observation_space", "action_space")},
    )


def dataset_summary(dataset: str | Path, interval: int = DEFAULT_INTERVAL) -> DatasetSummary:
    """Episodes, steps, spaces, returns, fingerprint and the eta histogram for `interval`."""
    if interval < 1:
        raise DatasetError(f"the interval must be at least 1, got {interval}")
    loaded = open_dataset(dataset)
    return summarize(loaded.id, loaded.episodes, loaded.environment, loaded.fingerprint, interval)


def download_dataset(dataset_id: str) -> str:
    """Hand a download to Minari (e.g. D4RL/pointmaze/medium-v2); one-line error without a network."""
    import minari

    if ids.exists(dataset_id):
        return dataset_id
    try:
        minari.download_dataset(dataset_id)
    except Exception as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DatasetError(
            f"could not download {dataset_id} through Minari ({first}); check the id with "
            "`minari list remote` and that this machine can reach the network"
        ) from None
    return dataset_id
