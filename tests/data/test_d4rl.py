"""The legacy D4RL import: episodes split at terminals and timeouts, next observations, bad files."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from marskit.data.d4rl import import_d4rl
from marskit.data.store import open_dataset
from marskit.errors import DatasetError

N, OBS, ACT = 10, 11, 3


def d4rl_file(path: Path, next_observations: bool, goal: bool = False) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    data = {
        "observations": rng.normal(size=(N, OBS)).astype(np.float32),
        "actions": rng.uniform(-1, 1, (N, ACT)).astype(np.float32),
        "rewards": np.arange(N, dtype=np.float32),
        # episodes: rows 0-2 (terminal), 3-6 (timeout), 7-9 (never ends)
        "terminals": np.array([0, 0, 1, 0, 0, 0, 0, 0, 0, 0], dtype=bool),
        "timeouts": np.array([0, 0, 0, 0, 0, 0, 1, 0, 0, 0], dtype=bool),
    }
    if next_observations:
        data["next_observations"] = rng.normal(size=(N, OBS)).astype(np.float32)
    with h5py.File(path, "w") as handle:
        for key, value in data.items():
            handle[key] = value
        handle["infos/qpos"] = np.zeros((N, 6))
    return data


def test_split_with_next_observations(tmp_path) -> None:
    data = d4rl_file(tmp_path / "hopper.hdf5", next_observations=True)
    summary = import_d4rl(tmp_path / "hopper.hdf5", "Hopper-v5", "d4rl/hopper-test-v0")
    assert (summary.episodes, summary.steps) == (3, 10)
    episodes = open_dataset("d4rl/hopper-test-v0").episodes
    assert [len(e) for e in episodes] == [3, 4, 3]
    first, second, third = episodes
    assert np.allclose(first.observations[:3], data["observations"][0:3])
    assert np.allclose(first.observations[3], data["next_observations"][2])
    assert np.allclose(second.observations[4], data["next_observations"][6])
    assert np.allclose(third.observations[3], data["next_observations"][9])
    assert np.array_equal(first.terminations, [False, False, True]) and not first.truncations.any()
    assert np.array_equal(second.truncations, [False, False, False, True]) and not second.terminations.any()
    assert third.truncations[-1] and not third.terminations.any()
    assert np.array_equal(np.concatenate([e.rewards for e in episodes]), data["rewards"])
    assert np.allclose(np.concatenate([e.actions for e in episodes]), data["actions"])


def test_split_without_next_observations_uses_the_following_row(tmp_path) -> None:
    data = d4rl_file(tmp_path / "hopper.hdf5", next_observations=False)
    import_d4rl(tmp_path / "hopper.hdf5", "Hopper-v5", "d4rl/hopper-test-v0")
    episodes = open_dataset("d4rl/hopper-test-v0").episodes
    # the trailing segment has no row after its last step: that step is dropped
    assert [len(e) for e in episodes] == [3, 4, 2]
    assert np.allclose(episodes[0].observations[3], data["observations"][3])
    assert np.allclose(episodes[2].observations[-1], data["observations"][9])
    assert episodes[2].truncations[-1]


def test_maze_goals_are_appended_by_the_shared_rule(tmp_path) -> None:
    rng = np.random.default_rng(1)
    with h5py.File(tmp_path / "maze.hdf5", "w") as handle:
        handle["observations"] = rng.normal(size=(N, 4))
        handle["actions"] = rng.uniform(-1, 1, (N, 2))
        handle["rewards"] = np.zeros(N)
        handle["terminals"] = np.zeros(N, bool)
        handle["timeouts"] = np.eye(N, dtype=bool)[4]
        handle["infos/goal"] = np.tile([[1.0, 2.0]], (N, 1))
    import_d4rl(tmp_path / "maze.hdf5", "PointMaze_UMaze-v3", "d4rl/maze-test-v0")
    loaded = open_dataset("d4rl/maze-test-v0")
    assert loaded.environment["obs_dim"] == 6
    assert np.allclose(loaded.episodes[0].observations[:, 4:], [1.0, 2.0])


def test_truncated_file_and_no_overwrite(tmp_path) -> None:
    d4rl_file(tmp_path / "hopper.hdf5", next_observations=True)
    data = (tmp_path / "hopper.hdf5").read_bytes()
    (tmp_path / "cut.hdf5").write_bytes(data[: len(data) // 3])
    with pytest.raises(DatasetError, match="truncated or corrupt"):
        import_d4rl(tmp_path / "cut.hdf5", "Hopper-v5", "d4rl/cut-v0")
    import_d4rl(tmp_path / "hopper.hdf5", "Hopper-v5", "d4rl/hopper-test-v0")
    with pytest.raises(DatasetError, match="d4rl/hopper-test-v1"):
        import_d4rl(tmp_path / "hopper.hdf5", "Hopper-v5", "d4rl/hopper-test-v0")


def test_missing_keys_and_wrong_env(tmp_path) -> None:
    with h5py.File(tmp_path / "bad.hdf5", "w") as handle:
        handle["observations"] = np.zeros((3, 11))
    with pytest.raises(DatasetError, match="missing actions"):
        import_d4rl(tmp_path / "bad.hdf5", "Hopper-v5", "d4rl/bad-v0")
    d4rl_file(tmp_path / "hopper.hdf5", next_observations=True)
    with pytest.raises(DatasetError, match="do not fit"):
        import_d4rl(tmp_path / "hopper.hdf5", "HalfCheetah-v5", "d4rl/bad-v0")
