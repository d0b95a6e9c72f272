"""The committed sample dataset: opens by path, has the documented size, installs into the store."""

from __future__ import annotations

import minari
import numpy as np

from marskit.data import SAMPLE_PATH, install_sample, open_dataset
from marskit.data.ids import dataset_folder
from tests.data.helpers import hopper

GOLDEN_FINGERPRINT = "5b42f36408b5afdb8e562b6aa141dbd0d118a92e57a055cc1029e8b6e24078dc"


def test_sample_opens_by_path_with_the_documented_size() -> None:
    sample = open_dataset(SAMPLE_PATH)
    assert sample.id == "marskit/hopper-sample-v0"
    assert sample.steps == 4000 and len(sample.episodes) == 194
    assert sample.environment["id"] == "Hopper-v5"
    assert (sample.environment["obs_dim"], sample.environment["act_dim"]) == (11, 3)
    assert sample.metadata["algorithm_name"] == "random" and sample.metadata["seed"] == 0
    actions = np.concatenate([e.actions for e in sample.episodes])
    assert actions.dtype == np.float32 and np.abs(actions).max() <= 1
    size = sum(p.stat().st_size for p in SAMPLE_PATH.rglob("*") if p.is_file())
    assert size < 2_000_000
    assert sample.fingerprint == GOLDEN_FINGERPRINT  # the committed bytes never change silently


def test_install_sample_is_idempotent_and_minari_sees_it() -> None:
    dataset_id = install_sample()
    assert install_sample() == dataset_id == "marskit/hopper-sample-v0"
    assert minari.load_dataset(dataset_id).total_steps == 4000
    assert open_dataset(dataset_id).fingerprint == open_dataset(SAMPLE_PATH).fingerprint
    assert dataset_folder(dataset_id).is_dir()


def test_the_readme_command_reproduces_the_sample() -> None:
    hopper("marskit/hopper-sample-v0", steps=4000, seed=0)
    again, committed = open_dataset("marskit/hopper-sample-v0"), open_dataset(SAMPLE_PATH)
    assert len(again.episodes) == len(committed.episodes)
    for new, old in zip(again.episodes, committed.episodes, strict=True):
        assert np.array_equal(new.actions, old.actions)  # the policy's RNG alone decides these
        assert np.allclose(new.observations, old.observations, atol=1e-6)  # MuJoCo across CPUs
        assert np.allclose(new.rewards, old.rewards, atol=1e-6)
        assert np.array_equal(new.terminations, old.terminations)
