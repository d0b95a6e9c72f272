"""The Ray backend on a local Ray instance: inputs travel to each task's scratch store, outputs come home."""

from __future__ import annotations

import shutil
import tempfile

import pytest

from marskit.artifacts import ArtifactStore
from marskit.sweep import run_sweep, spec_from_dict
from marskit.sweep.report import read_records
from tests.finetune.helpers import tiny_representation
from tests.sweep.helpers import tiny_spec

ray = pytest.importorskip("ray", reason="the Ray backend needs the ray extra: pip install -e '.[ray]'")


@pytest.fixture
def local_ray():
    # Ray's socket paths must stay under ~107 characters: a short folder of our own, removed after
    folder = tempfile.mkdtemp(prefix="mkray-", dir="/tmp")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, _temp_dir=folder)
    yield
    ray.shutdown()
    shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.slow
def test_ray_trials_run_in_scratch_stores_and_their_artifacts_travel_home(tmp_path, local_ray) -> None:
    from marskit.sweep.ray_backend import RayBackend

    rep = tiny_representation("rep", interval=4)
    # representation updates read the pretraining data: the dataset travels to the node as well
    finetune = {
        **tiny_spec()["finetune"],
        "representation_updates": True,
        "representation_every": 200,
        "representation_steps": 2,
    }
    spec = spec_from_dict(tiny_spec(representation=rep, finetune=finetune))
    scratch = tmp_path / "scratch"
    result = run_sweep(spec, tmp_path / "out", RayBackend(workers=2, scratch=str(scratch)))
    records = read_records(tmp_path / "out")
    assert sorted((r["method"], r["status"]) for r in records.values()) == [
        ("frameskip", "ok"),
        ("mars", "ok"),
    ]
    store = ArtifactStore()
    for record in records.values():
        policy = store.load(record["policy"], kind="policy")  # home, every hash verified
        assert str(policy.path).startswith(str(store.root))
    mars = next(r for r in records.values() if r["method"] == "mars")
    assert store.lineage(mars["policy"])[1]["status"] == "verified"  # its parent is the driver's rep
    assert not any(scratch.iterdir())  # each scratch store is removed once its task succeeded
    assert result.progress.finished == 2
