"""Pretraining: the artifact, the run folder, resume to identical weights, early stopping, refusals."""

from __future__ import annotations

import json
import math

import pytest
import torch

from marskit.artifacts import ArtifactStore
from marskit.core.config import config_to_dict
from marskit.core.home import runs_root
from marskit.core.runs import Run
from marskit.errors import ConfigError, DatasetError, RunError
from marskit.representation import RepresentationConfig, load_representation, pretrain_episodes

from .helpers import PARENT, synthetic_environment, synthetic_episodes, tiny_config


def _pretrain(config: RepresentationConfig, **kwargs):
    return pretrain_episodes(
        synthetic_episodes(),
        synthetic_environment(),
        [PARENT],
        config,
        name=kwargs.pop("name", "rep"),
        device="cpu",
        **kwargs,
    )


def test_artifact_records_config_parents_and_validation_metrics() -> None:
    config = tiny_config()
    artifact = _pretrain(config)
    manifest = ArtifactStore().load(artifact.ref).manifest  # as read back from disk
    assert manifest["kind"] == "representation" and manifest["parents"] == [PARENT]
    assert manifest["config"] == json.loads(json.dumps(config_to_dict(config)))
    assert manifest["environment"] == synthetic_environment()
    for key in ("loss", "reconstruction", "zeta", "kl", "dynamics", "relative_error"):
        assert math.isfinite(manifest["metrics"][f"validation/{key}"])
    run = Run(runs_root() / manifest["metrics"]["run_id"])
    assert run.recorded()["config"] == manifest["config"]
    assert [row["step"] for row in run.read_log("train")] == [10, 20, 30, 40]
    assert set(run.read_log("validation")[0]) >= {"step", "loss", "kl", "relative_error"}
    rep = load_representation(artifact.ref)
    assert (rep.interval, rep.latent_dim, rep.obs_dim, rep.act_dim) == (4, 3, 4, 2)
    assert torch.all(rep.model.latent_half_width > 0)


def test_resume_gives_the_weights_of_an_uninterrupted_run() -> None:
    config = tiny_config()
    straight = _pretrain(config, name="straight").tensors()

    def interrupt(done: int, total: int, metrics: dict[str, float]) -> None:
        if done >= 30:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _pretrain(config, name="resumed", progress=interrupt)
    assert ArtifactStore().versions("resumed") == []  # nothing half-written
    (run_folder,) = [p for p in runs_root().iterdir() if p.name.startswith("pretrain-resumed")]
    resumed = _pretrain(config, name="resumed", resume=run_folder.name)
    assert resumed.manifest["metrics"]["run_id"] == run_folder.name
    tensors = resumed.tensors()
    assert all(torch.equal(straight[k], tensors[k]) for k in straight)
    steps = [row["step"] for row in Run(run_folder).read_log("train")]
    assert steps == [10, 20, 30, 40]  # the rows after the checkpoint were not logged twice


def test_resume_refuses_another_config() -> None:
    def interrupt(done: int, total: int, metrics: dict[str, float]) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _pretrain(tiny_config(eval_interval=20), progress=interrupt)
    (run_folder,) = list(runs_root().iterdir())
    with pytest.raises(RunError, match="stopped before its first checkpoint: nothing can be resumed"):
        _pretrain(tiny_config(eval_interval=20), resume=run_folder.name)
    with pytest.raises(RunError, match="no run"):
        _pretrain(tiny_config(), resume="pretrain-missing")


def test_early_stopping_on_a_flat_validation_loss() -> None:
    artifact = _pretrain(tiny_config(lr=1e-30, patience=1, steps=100))
    assert artifact.manifest["metrics"]["stopped_early"] is True
    assert artifact.manifest["metrics"]["steps_done"] == 20


def test_interval_longer_than_every_episode_is_a_dataset_error() -> None:
    with pytest.raises(DatasetError, match="no window of 40 steps"):
        _pretrain(tiny_config(interval=40))


@pytest.mark.parametrize(
    "overrides",
    [
        {"latent_dim": 0},
        {"steps": -1},
        {"kl_weight": math.nan},
        {"beta": math.inf},
        {"val_fraction": 1.0},
        {"checkpoint_interval": 15},
        {"bound_percentiles": (98.0, 2.0)},
    ],
)
def test_invalid_configs_are_refused(overrides) -> None:
    with pytest.raises(ConfigError):
        tiny_config(**overrides)
