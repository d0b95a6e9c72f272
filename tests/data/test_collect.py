"""Collection into Minari: exact round trip, Minari's own readers, determinism, no overwrite, atomicity."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import minari
import numpy as np
import pytest
from minari.cli import app as minari_app
from typer.testing import CliRunner

from marskit.artifacts.hashing import sha256_file
from marskit.data import ids, writer
from marskit.data.collect import collect
from marskit.data.episodes import Episode
from marskit.data.store import open_dataset
from marskit.envs.make import make_env
from marskit.errors import ConfigError, DatasetError
from marskit_cli.main import app as marskit_app
from tests.data.helpers import hopper, same_episodes


def test_round_trip_matches_the_env_stepped_by_hand() -> None:
    summary = hopper(steps=300, seed=3)
    loaded = open_dataset("tests/hopper-v0")
    assert summary.steps == loaded.steps == 300
    assert summary.episodes == len(loaded.episodes)
    env = make_env("Hopper-v5")
    for index, episode in enumerate(loaded.episodes):
        obs, _ = env.reset(seed=3 if index == 0 else None)
        assert np.array_equal(episode.observations[0], obs)
        assert episode.actions.dtype == np.float32
        assert np.all(episode.actions >= -1) and np.all(episode.actions <= 1)
        for t, action in enumerate(episode.actions):
            obs, reward, terminated, truncated, _ = env.step(action)
            assert np.array_equal(episode.observations[t + 1], obs)
            assert episode.rewards[t] == reward
            assert episode.terminations[t] == terminated
            last = t == len(episode) - 1
            # the last episode is cut by the step budget: stored as truncated
            assert episode.truncations[t] == (truncated or (last and not terminated))
        assert episode.terminations[-1] or episode.truncations[-1]


def test_minari_reads_it_with_its_own_api_and_cli() -> None:
    summary = hopper(steps=200, seed=1, description="two hundred steps")
    dataset = minari.load_dataset("tests/hopper-v0")
    assert dataset.total_steps == 200 and dataset.total_episodes == summary.episodes
    assert dataset.env_spec.id == "Hopper-v5"
    metadata = dataset.storage.metadata
    assert metadata["algorithm_name"] == "random"
    assert metadata["description"] == "two hundred steps"
    assert metadata["seed"] == 1
    first = dataset[0]
    assert first.observations.shape == (len(first.actions) + 1, 11)
    shown = CliRunner().invoke(minari_app, ["show", "tests/hopper-v0"])
    assert shown.exit_code == 0, shown.output
    assert "tests/hopper-v0" in shown.output and "Hopper-v5" in shown.output


def test_same_seed_same_dataset_with_one_and_two_processes() -> None:
    hopper("tests/a-v0", steps=250, seed=5)
    hopper("tests/b-v0", steps=250, seed=5)
    hopper("tests/c-v0", steps=250, seed=6)
    one = [open_dataset(f"tests/{n}-v0").episodes for n in "abc"]
    assert same_episodes(one[0], one[1]) and not same_episodes(one[0], one[2])
    hopper("tests/d-v0", steps=250, seed=5, num_envs=2)
    hopper("tests/e-v0", steps=250, seed=5, num_envs=2)
    two = [open_dataset(f"tests/{n}-v0") for n in "de"]
    assert two[0].steps == 250
    assert same_episodes(two[0].episodes, two[1].episodes)
    # the HDF5 bytes are identical too (the metadata differs only by the id)
    files = [sha256_file(d.path / "data" / "main_data.hdf5") for d in two]
    assert files[0] == files[1]


def test_episode_budget() -> None:
    summary = collect("Hopper-v5", "colored:1", steps=None, episodes=4, seed=0, dataset_id="tests/ep-v0")
    assert summary.episodes == 4
    assert all(e.terminations[-1] or e.truncations[-1] for e in open_dataset("tests/ep-v0").episodes)


def test_never_overwrites_and_suggests_the_next_version() -> None:
    hopper("tests/hopper-v0", steps=50)
    hopper("tests/hopper-v3", steps=50)
    before = open_dataset("tests/hopper-v0").fingerprint
    with pytest.raises(DatasetError, match="use --dataset-id tests/hopper-v4"):
        hopper("tests/hopper-v0", steps=50, seed=9)
    assert open_dataset("tests/hopper-v0").fingerprint == before
    assert ids.next_free_id("fresh/name-v0") == "fresh/name-v1"


def test_bad_ids_and_budgets_are_refused() -> None:
    with pytest.raises(DatasetError, match="namespace/name-vN"):
        hopper("no-version", steps=10)
    with pytest.raises(ConfigError, match="exactly one"):
        collect("Hopper-v5", "random", steps=10, episodes=2, seed=0, dataset_id="tests/x-v0")
    with pytest.raises(DatasetError, match="colored:BETA"):
        collect("Hopper-v5", "colored:pink", steps=10, episodes=None, seed=0, dataset_id="tests/x-v0")


def test_a_failure_midway_leaves_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(writer, "_write_episodes", broken)
    with pytest.raises(OSError, match="disk full"):
        hopper("tests/broken-v0", steps=50)
    root = ids.store_root()
    assert not (root / "tests" / "broken-v0").exists()
    assert not [p for p in root.iterdir() if p.name.startswith(".")]  # no staging folder left
    assert "tests/broken-v0" not in minari.list_local_datasets()


def test_pointmaze_stores_the_envs_own_dict_observations() -> None:
    collect("PointMaze_UMaze-v3", "waypoint", steps=120, episodes=None, seed=0, dataset_id="tests/maze-v0")
    loaded = open_dataset("tests/maze-v0")  # marskit flattens at load time: observation ++ goal
    assert loaded.environment["obs_dim"] == 6 and loaded.environment["id"] == "PointMaze_UMaze-v3"
    dataset = minari.load_dataset("tests/maze-v0")
    assert set(dataset.observation_space.spaces) == {"observation", "desired_goal", "achieved_goal"}
    raw = next(iter(dataset.iterate_episodes()))
    flat = np.concatenate([raw.observations["observation"], raw.observations["desired_goal"]], axis=1)
    assert np.array_equal(loaded.episodes[0].observations, flat)
    assert np.array_equal(raw.observations["achieved_goal"], raw.observations["observation"][:, :2])
    assert raw.infos == {}  # an (empty) infos group per episode, as Minari writes one
    assert dataset.env_spec.kwargs["continuing_task"] is True
    assert dataset.env_spec.kwargs["reset_target"] is True
    assert dataset.env_spec.additional_wrappers == ()  # nothing of marskit in the stored spec
    evaluation = dataset.storage.metadata["eval_env_spec"]
    assert '"continuing_task": false' in evaluation and '"reset_target": false' in evaluation
    assert any(r.startswith("gymnasium-robotics>=") for r in dataset.storage.metadata["requirements"])


REBUILD = """
import sys
sys.modules["marskit"] = None  # importing marskit now fails: Minari must manage alone
import minari, numpy as np
dataset = minari.load_dataset("tests/maze-v0")
env = dataset.recover_environment()
obs, _ = env.reset(seed=0)
first = next(iter(dataset.iterate_episodes())).observations
assert all(np.array_equal(obs[k], first[k][0]) for k in obs), "the rebuilt env starts where the data does"
evaluation = dataset.recover_environment(eval_env=True)
print(type(env.unwrapped).__name__, evaluation.unwrapped.continuing_task, evaluation.unwrapped.reset_target)
"""


def test_minari_rebuilds_the_pointmaze_env_without_marskit() -> None:
    collect("PointMaze_UMaze-v3", "random", steps=50, episodes=None, seed=0, dataset_id="tests/maze-v0")
    result = subprocess.run([sys.executable, "-c", REBUILD], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split() == ["PointMazeEnv", "False", "False"]


def test_minari_show_prints_author_and_permalink(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("MARSKIT_AUTHOR", "Someone Else")  # a lab default, which --config overrides ...
    monkeypatch.setenv("MARSKIT_AUTHOR_EMAIL", "ada@example.org")  # ... and one that stands
    config = tmp_path / "lab.toml"
    config.write_text('author = "Ada Lab"\n')
    options = ["--steps", "30", "--dataset-id", "tests/hopper-v0", "--config", str(config)]
    options += ["--code-permalink", "https://example.org/lab/code"]
    result = CliRunner().invoke(marskit_app, ["collect", "Hopper-v5", *options])
    assert result.exit_code == 0, result.output
    minari_cli = Path(sys.executable).parent / "minari"
    result = subprocess.run(
        [str(minari_cli), "show", "tests/hopper-v0"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr[-2000:]
    for expected in ("Ada Lab", "ada@example.org", "https://example.org/lab/code", "Evaluation Environment"):
        assert expected in result.stdout
    assert "Not provided" not in result.stdout and "Someone Else" not in result.stdout


def test_flat_pointmaze_datasets_of_marskit_0_1_still_load(monkeypatch: pytest.MonkeyPatch) -> None:
    """Before goal envs kept their Dict, a maze dataset was flat, its spec naming marskit's wrapper."""
    env = make_env("PointMaze_UMaze-v3")
    monkeypatch.setattr(writer, "stored_spaces", lambda e: (e.observation_space, e.action_space, e.spec))
    obs, _ = env.reset(seed=0)
    observations, actions = [obs], []
    for _ in range(5):
        actions.append(env.action_space.sample().astype(np.float32))
        observations.append(env.step(actions[-1])[0])
    flags = np.zeros(5, dtype=bool)
    episode = Episode(np.array(observations), np.array(actions), np.zeros(5), flags, flags | [0, 0, 0, 0, 1])
    writer.write_dataset(
        "tests/old-maze-v0",
        [episode],
        env=env,
        observation_space=env.observation_space,
        action_space=env.action_space,
        algorithm_name="random",
        description="as marskit 0.1 wrote it",
    )
    assert (
        "marskit.envs.make:FlattenGoalObservation"
        in minari.load_dataset("tests/old-maze-v0").storage.metadata["env_spec"]
    )
    loaded = open_dataset("tests/old-maze-v0")
    assert np.array_equal(loaded.episodes[0].observations, episode.observations)
    assert loaded.environment["id"] == "PointMaze_UMaze-v3" and loaded.environment["obs_dim"] == 6
