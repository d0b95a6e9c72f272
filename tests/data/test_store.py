"""Loading: ids and paths, Dict flattening, summaries, and a one-line DatasetError for every bad input."""

from __future__ import annotations

import shutil
import warnings

import gymnasium as gym
import h5py
import minari
import numpy as np
import pytest
from minari.data_collector import EpisodeBuffer

from marskit.data import ids, store
from marskit.data.store import dataset_summary, download_dataset, list_datasets, open_dataset
from marskit.envs.make import flatten_observation
from marskit.errors import DatasetError
from tests.data.helpers import hopper


def minari_dataset(
    dataset_id: str, observation_space: gym.Space, action_space: gym.Space, buffers: list[EpisodeBuffer]
) -> None:
    """A dataset written by Minari's own writer (as a downloaded one would be)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        minari.create_dataset_from_buffers(
            dataset_id,
            buffers,
            observation_space=observation_space,
            action_space=action_space,
            algorithm_name="test",
        )


def test_open_by_id_and_by_path_agree() -> None:
    hopper(steps=120)
    by_id = open_dataset("tests/hopper-v0")
    by_path = open_dataset(ids.dataset_folder("tests/hopper-v0"))
    by_data = open_dataset(ids.dataset_folder("tests/hopper-v0") / "data")
    assert by_id.fingerprint == by_path.fingerprint == by_data.fingerprint
    assert by_id.id == by_path.id == "tests/hopper-v0"
    assert by_id.parent == {"type": "dataset", "id": "tests/hopper-v0", "fingerprint": by_id.fingerprint}
    assert by_id.environment == {
        "id": "Hopper-v5",
        "obs_dim": 11,
        "act_dim": 3,
        "action_low": [-1.0] * 3,
        "action_high": [1.0] * 3,
    }
    assert list_datasets() == ["tests/hopper-v0"]


def test_goal_dict_observations_are_flattened_by_the_shared_rule() -> None:
    box = gym.spaces.Box(-np.inf, np.inf, (4,), np.float64)
    goal = gym.spaces.Box(-np.inf, np.inf, (2,), np.float64)
    space = gym.spaces.Dict({"achieved_goal": goal, "desired_goal": goal, "observation": box})
    rng = np.random.default_rng(0)
    obs = {
        "achieved_goal": rng.normal(size=(6, 2)),
        "desired_goal": rng.normal(size=(6, 2)),
        "observation": rng.normal(size=(6, 4)),
    }
    minari_dataset(
        "D4RL/maze/tiny-v0",
        space,
        gym.spaces.Box(-1, 1, (2,), np.float32),
        [
            EpisodeBuffer(
                observations=obs,
                actions=rng.uniform(-1, 1, (5, 2)).astype(np.float32),
                rewards=np.zeros(5),
                terminations=np.zeros(5, bool),
                truncations=np.eye(5, dtype=bool)[4],
            )
        ],
    )
    loaded = open_dataset("D4RL/maze/tiny-v0")
    expected = np.array([flatten_observation({k: v[i] for k, v in obs.items()}) for i in range(6)])
    assert np.array_equal(loaded.episodes[0].observations, expected)
    assert loaded.environment["obs_dim"] == 6 and loaded.environment["id"] is None


def test_summary_counts_every_window() -> None:
    hopper(steps=400)
    loaded = open_dataset("tests/hopper-v0")
    summary = dataset_summary("tests/hopper-v0", interval=4)
    returns = [e.rewards.sum() for e in loaded.episodes]
    assert summary.steps == 400 and summary.episodes == len(loaded.episodes)
    assert summary.return_mean == pytest.approx(np.mean(returns))
    assert summary.return_max == pytest.approx(max(returns))
    assert sum(summary.eta_counts) == sum(max(len(e) - 3, 0) for e in loaded.episodes)
    assert 0.2 < summary.eta_mean < 0.45  # uniform actions: E|a - b| / 2 = 1/3
    assert summary.fingerprint == loaded.fingerprint


def test_unknown_id_lists_the_local_ones() -> None:
    hopper(steps=20)
    with pytest.raises(
        DatasetError, match=r"unknown dataset 'tests/nope-v0'.*local datasets: tests/hopper-v0"
    ):
        open_dataset("tests/nope-v0")


def test_a_folder_that_is_not_a_dataset(tmp_path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="not a Minari dataset folder"):
        open_dataset(tmp_path / "empty")


def test_truncated_hdf5_is_a_dataset_error() -> None:
    hopper(steps=200)
    file = ids.dataset_folder("tests/hopper-v0") / "data" / "main_data.hdf5"
    data = file.read_bytes()
    file.write_bytes(data[: len(data) // 2])
    with pytest.raises(DatasetError, match="truncated or corrupt") as error:
        open_dataset("tests/hopper-v0")
    assert "\n" not in str(error.value)


def test_nan_names_the_episode() -> None:
    hopper(steps=200)
    file = ids.dataset_folder("tests/hopper-v0") / "data" / "main_data.hdf5"
    with h5py.File(file, "a") as handle:
        handle["episode_2/observations"][1, 0] = np.nan
    with pytest.raises(DatasetError, match="episode 2 has NaN or inf in its observations"):
        open_dataset("tests/hopper-v0")


def test_non_box_actions_are_refused() -> None:
    box = gym.spaces.Box(-1, 1, (3,), np.float32)
    minari_dataset(
        "tests/discrete-v0",
        box,
        gym.spaces.Discrete(2),
        [
            EpisodeBuffer(
                observations=np.zeros((3, 3), np.float32),
                actions=np.array([0, 1]),
                rewards=np.zeros(2),
                terminations=np.array([False, True]),
                truncations=np.zeros(2, bool),
            )
        ],
    )
    with pytest.raises(DatasetError, match="not a 1-D Box"):
        open_dataset("tests/discrete-v0")


def test_an_empty_dataset_is_refused() -> None:
    box = gym.spaces.Box(-1, 1, (3,), np.float32)
    minari_dataset("tests/empty-v0", box, box, [])
    with pytest.raises(DatasetError, match="empty"):
        open_dataset("tests/empty-v0")


def test_download_without_a_network_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    def offline(dataset_id: str) -> None:
        raise ConnectionError("Failed to resolve 'huggingface.co'\nmore detail")

    monkeypatch.setattr(minari, "download_dataset", offline)
    with pytest.raises(DatasetError, match="could not download D4RL/pointmaze/umaze-v2") as error:
        download_dataset("D4RL/pointmaze/umaze-v2")
    assert "\n" not in str(error.value)


def test_copied_dataset_keeps_its_fingerprint(tmp_path) -> None:
    hopper(steps=50)
    copy = tmp_path / "copy"
    shutil.copytree(ids.dataset_folder("tests/hopper-v0"), copy)
    assert open_dataset(copy).fingerprint == open_dataset("tests/hopper-v0").fingerprint
    assert store.resolve(copy) == copy / "data"
