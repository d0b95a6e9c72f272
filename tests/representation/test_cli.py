"""`marskit pretrain` in-process: exit 0 with the ref, run id and metrics; 1 on errors; 2 on usage."""

from __future__ import annotations

import pytest
import torch
from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit.home import runs_root
from marskit.representation import load_representation

pytest.importorskip("marskit.data.collect")

DATASET = "test/hopper-random-v0"
TINY = ["--interval", "4", "--latent-dim", "3", "--hidden", "32", "--steps", "40", "--seed", "1"]


@pytest.fixture
def dataset() -> str:
    from marskit.data.collect import collect

    collect("Hopper-v5", "random", steps=600, episodes=None, seed=0, dataset_id=DATASET)
    return DATASET


def _invoke(*args: str):
    from marskit_cli.main import app

    return CliRunner().invoke(app, list(args))


def test_pretrain_prints_the_ref_run_and_metrics(dataset: str, tmp_path) -> None:
    config = tmp_path / "rep.toml"
    config.write_text("eval_interval = 20\ncheckpoint_interval = 20\nkl_weight = 0.1\n")
    result = _invoke(
        "pretrain",
        dataset,
        *TINY,
        "--name",
        "hop",
        "--config",
        str(config),
        "--device",
        "cpu",
        "--no-dynamics",
    )
    assert result.exit_code == 0, result.output
    assert "hop:v1" in result.output and "validation/relative_error" in result.output
    run_id = ArtifactStore().load("hop").manifest["metrics"]["run_id"]
    assert run_id in result.output
    manifest = ArtifactStore().load("hop").manifest
    assert manifest["config"]["kl_weight"] == 0.1 and manifest["config"]["use_dynamics"] is False
    assert manifest["parents"][0]["id"] == dataset
    assert load_representation("hop").obs_dim == 11


def test_resume_from_the_command_line(dataset: str) -> None:
    first = _invoke("pretrain", dataset, *TINY, "--name", "hop", "--device", "cpu")
    assert first.exit_code == 0, first.output
    (run,) = [p.name for p in runs_root().iterdir()]
    again = _invoke("pretrain", dataset, "--name", "hop", "--resume", run, "--device", "cpu")
    assert again.exit_code == 0, again.output
    first_weights, resumed = (ArtifactStore().load(f"hop:v{k}").tensors() for k in (1, 2))
    assert all(torch.equal(first_weights[k], resumed[k]) for k in first_weights)
    other = _invoke("pretrain", dataset, "--name", "hop", "--resume", run, "--steps", "80")
    assert other.exit_code == 1 and "steps" in other.output


@pytest.mark.parametrize(
    "args",
    [
        ["--latent-dim", "0"],
        ["--steps", "-5"],
        ["--kl-weight", "nan"],
        ["--reduction", "median"],
        ["--device", "tpu"],
    ],
)
def test_usage_errors_exit_2(args: list[str]) -> None:
    result = _invoke("pretrain", DATASET, "--name", "hop", *args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output


def test_errors_exit_1_with_one_line(dataset: str) -> None:
    missing = _invoke("pretrain", "test/nothing-v0", *TINY, "--name", "hop")
    assert missing.exit_code == 1 and "Traceback" not in missing.output
    too_long = _invoke("pretrain", dataset, "--interval", "500", "--steps", "1", "--name", "hop")
    assert too_long.exit_code == 1 and "no window of 500 steps" in too_long.output
    assert ArtifactStore().versions("hop") == []


def test_library_pretrain_on_a_collected_dataset(dataset: str) -> None:
    from marskit.data.store import open_dataset
    from marskit.representation import RepresentationConfig, pretrain

    config = RepresentationConfig(
        interval=4, latent_dim=3, hidden=32, steps=20, eval_interval=10, checkpoint_interval=20
    )
    artifact = pretrain(dataset, config, name="lib", device="cpu")
    assert artifact.manifest["parents"] == [open_dataset(dataset).parent]
    rep = load_representation("lib:latest")
    assert rep.decode([0.0] * 11, [0.0] * 4).shape == (4, 3)
