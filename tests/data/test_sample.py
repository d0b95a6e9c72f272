"""The committed sample dataset: opens by path, has the documented size, installs into the store."""

from __future__ import annotations

import minari
import numpy as np

from marskit.data import SAMPLE_PATH, install_sample, open_dataset
from marskit.data.ids import dataset_folder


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


def test_install_sample_is_idempotent_and_minari_sees_it() -> None:
    dataset_id = install_sample()
    assert install_sample() == dataset_id == "marskit/hopper-sample-v0"
    assert minari.load_dataset(dataset_id).total_steps == 4000
    assert open_dataset(dataset_id).fingerprint == open_dataset(SAMPLE_PATH).fingerprint
    assert dataset_folder(dataset_id).is_dir()
