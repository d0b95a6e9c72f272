"""collect -> pretrain -> finetune -> evaluate -> lineage -> plot, through the CLI, in-process."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit_cli.main import app

runner = CliRunner()

FINETUNE_TOML = """
steps = 2400
learning_starts = 400
eval_every = 1200
eval_episodes = 1
checkpoint_every = 800
representation_every = 800
representation_steps = 20
[learner]
batch_size = 32
hidden = [32, 32]
"""


def invoke(*args: str) -> str:
    result = runner.invoke(app, list(args))
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    return result.output


def test_pipeline_through_the_cli(tmp_path: Path) -> None:
    invoke(
        "collect",
        "Hopper-v5",
        "--policy",
        "random",
        "--steps",
        "1500",
        "--seed",
        "0",
        "--dataset-id",
        "e2e/hopper-v0",
    )
    invoke(
        "pretrain",
        "e2e/hopper-v0",
        "--interval",
        "8",
        "--latent-dim",
        "8",
        "--steps",
        "60",
        "--seed",
        "0",
        "--name",
        "rep",
        "--hidden",
        "32",
        "--device",
        "cpu",
    )
    config = tmp_path / "finetune.toml"
    config.write_text(FINETUNE_TOML)
    out = invoke(
        "finetune",
        "rep",
        "--env",
        "Hopper-v5",
        "--algo",
        "td3",
        "--schedule",
        "constant:8",
        "--seed",
        "1",
        "--name",
        "pol",
        "--config",
        str(config),
        "--device",
        "cpu",
    )
    assert "policy pol:v1" in out
    policy = ArtifactStore().load("pol")
    assert policy.manifest["config"]["steps"] == 2400 and policy.manifest["config"]["seed"] == 1
    assert policy.manifest["config"]["learner"]["hidden"] == [32, 32]
    assert "td3" not in policy.manifest["config"] and "ppo" not in policy.manifest["config"]
    out = invoke("evaluate", "pol", "--episodes", "2", "--schedule", "uniform:10")
    assert "return mean" in out
    out = invoke("artifacts", "lineage", "pol")
    assert out.index("pol:v1") < out.index("rep:v1") < out.index("e2e/hopper-v0")
    png = tmp_path / "curves.png"
    invoke("plot", "pol", "--out", str(png))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_stage_errors_are_one_line() -> None:
    result = runner.invoke(app, ["finetune", "missing-rep", "--env", "Hopper-v5"])
    assert result.exit_code == 1
    assert result.output.strip().startswith("marskit: error: no artifact named 'missing-rep'")
    assert len(result.output.strip().splitlines()) == 1
    result = runner.invoke(app, ["finetune", "rep", "--steps", "-5"])
    assert result.exit_code == 2
    result = runner.invoke(app, ["baseline", "sideways", "--env", "Hopper-v5"])
    assert result.exit_code == 2 and "not ideal, frameskip or advance" in result.output
    result = runner.invoke(app, ["finetune", "--resume", "no-such-run"])
    assert result.exit_code == 1 and "no run 'no-such-run' to resume" in result.output


def test_quickstart_runs_the_whole_pipeline() -> None:
    out = invoke(
        "quickstart", "--finetune-steps", "1600", "--pretrain-steps", "40", "--dataset-steps", "1200"
    )
    for expected in (
        "dataset quickstart/hopper-random-v0",
        "representation quickstart-hopper-rep:v1",
        "policy quickstart-hopper-mars:v1",
        "evaluation return",
        "learning curve",
    ):
        assert expected in out, out
