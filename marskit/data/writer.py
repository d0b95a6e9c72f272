"""Writing episodes as a Minari dataset, atomically and never over an existing one.

Minari's `create_dataset_from_buffers` writes into `MINARI_DATASETS_PATH/ID/` as it goes, so a crash
would leave a half-written dataset that `minari list` shows. We point Minari at a hidden staging
folder inside the store (same filesystem; Minari skips hidden folders), complete the dataset there
and rename it into place.
"""

from __future__ import annotations

import contextlib
import logging
import os
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import h5py
import minari
import numpy as np
from minari.namespace import create_namespace, list_local_namespaces

from marskit.core.atomic import staging_dir
from marskit.data import ids
from marskit.data.episodes import Episode
from marskit.errors import DatasetError

log = logging.getLogger(__name__)
_FIELDS = ("observations", "actions", "rewards", "terminations", "truncations")


@contextlib.contextmanager
def _minari_root(path: Path) -> Iterator[None]:
    """Minari reads its root from the environment on every call; swap it for the block."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield
    finally:
        if old is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def _write_episodes(file: Path, episodes: Sequence[Episode], seeds: Sequence[int | None]) -> None:
    """Append episodes to a Minari HDF5 file in Minari's own layout (one `episode_i` group each).

    Minari's writer makes every array chunked and resizable so that it can be appended to; for the
    ~20-step episodes of random Hopper that costs ~4 ms and ~16 KB per episode, more than the
    collection itself. Datasets here are immutable, so contiguous arrays lose nothing: the file is
    4x smaller, written 4x faster, and Minari reads both layouts the same way. The arrays go
    through h5py's low-level calls, which skip a third of the per-array Python overhead.
    """
    types: dict[np.dtype, h5py.h5t.TypeID] = {}
    creation = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    creation.set_obj_track_times(False)  # no timestamps: the same data gives the same bytes
    with h5py.File(file, "a", track_order=True) as handle:
        for index, (episode, seed) in enumerate(zip(episodes, seeds, strict=True)):
            group = handle.create_group(f"episode_{index}", track_order=True)
            group.attrs["id"] = index
            if seed is not None:
                group.attrs["seed"] = seed
            group.attrs["total_steps"] = len(episode)
            for name in _FIELDS:
                array = np.ascontiguousarray(getattr(episode, name))
                if array.dtype not in types:
                    types[array.dtype] = h5py.h5t.py_create(array.dtype, logical=True)
                space = h5py.h5s.create_simple(array.shape)
                dataset = h5py.h5d.create(group.id, name.encode(), types[array.dtype], space, dcpl=creation)
                dataset.write(h5py.h5s.ALL, h5py.h5s.ALL, array)


def write_dataset(
    dataset_id: str,
    episodes: Sequence[Episode],
    *,
    env: gym.Env | None,
    observation_space: gym.spaces.Box,
    action_space: gym.spaces.Box,
    algorithm_name: str,
    description: str,
    seeds: Sequence[int | None] | None = None,
    extra_metadata: dict[str, Any] | None = None,
) -> Path:
    """Write `episodes` as dataset `dataset_id` in Minari's store and return its folder.

    `env` supplies the recorded env spec (None for imports without an environment); the spaces are
    given explicitly because observations are stored flat even where the env's are a Dict.
    """
    ids.require_free(dataset_id)
    if not episodes:
        raise DatasetError(f"{dataset_id}: no episodes to write")
    root = ids.store_root()
    namespace = ids.parse_id(dataset_id)[0]
    with staging_dir(root, prefix=".marskit-staging-") as staged:
        with _minari_root(staged), warnings.catch_warnings():
            # Minari warns about every unset optional field (author, permalink, eval env).
            warnings.simplefilter("ignore", UserWarning)
            # Minari records the spec, spaces and metadata; the episodes follow in its layout.
            dataset = minari.create_dataset_from_buffers(
                dataset_id,
                [],
                env=env,
                observation_space=observation_space,
                action_space=action_space,
                algorithm_name=algorithm_name,
                description=description,
                data_format="hdf5",
            )
            data = staged / dataset_id / "data"
            _write_episodes(data / "main_data.hdf5", episodes, seeds or [None] * len(episodes))
            dataset.storage.update_metadata(
                {
                    "total_episodes": len(episodes),
                    "total_steps": int(sum(len(e) for e in episodes)),
                    "dataset_size": dataset.storage.get_size(),
                    **(extra_metadata or {}),
                }
            )
        if namespace is not None and namespace not in list_local_namespaces():
            create_namespace(namespace)
        final = ids.dataset_folder(dataset_id)
        final.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.rename(staged / dataset_id, final)
        except OSError:
            # Another writer won the race for this id between the check and the rename.
            ids.require_free(dataset_id)
            raise
    log.info("wrote dataset %s (%d episodes) to %s", dataset_id, len(episodes), final)
    return final
