"""`marskit pretrain` in-process: exit 0 with the ref, run id and metrics; 1 on errors; 2 on usage."""

from __future__ import annotations

import pytest
import torch
from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit.core.home import runs_root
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


def test_resume_from_the_command_line(dataset: str, tmp_path) -> None:
    """The run id alone resumes an interrupted run to the weights of an uninterrupted one; a changed
    option and a finished run are refused."""
    from marskit.errors import RunError
    from marskit.representation import pretrain, pretrain_config

    toml = tmp_path / "rep.toml"
    toml.write_text("eval_interval = 10\ncheckpoint_interval = 10\n")
    assert _invoke("pretrain", dataset, *TINY, "--name", "full", "--config", str(toml)).exit_code == 0
    values = dict(interval=4, latent_dim=3, hidden=32, steps=40, seed=1)
    config = pretrain_config(toml, values)

    def interrupt(done: int, total: int, metrics: dict) -> None:
        if done >= 25:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        pretrain(dataset, config, name="hop", device="cpu", progress=interrupt)
    (run,) = [p.name for p in runs_root().iterdir() if "-hop-" in p.name]
    other = _invoke("pretrain", "--resume", run, "--steps", "80")
    assert other.exit_code != 0 and "steps=40" in other.output
    again = _invoke("pretrain", "--resume", run, "--device", "cpu")
    assert again.exit_code == 0, again.output
    full, resumed = (ArtifactStore().load(name).tensors() for name in ("full", "hop"))
    assert all(torch.equal(full[k], resumed[k]) for k in full)
    with pytest.raises(RunError, match="has finished; it made hop:v1"):
        pretrain(None, resume=run)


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
