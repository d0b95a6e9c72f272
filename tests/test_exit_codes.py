"""One mistake, one exit code: usage and config mistakes exit 2 in every stage, data and refs 1."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from marskit_cli.main import app

runner = CliRunner()
BAD_TOML = "bad.toml"
STAGES = [
    ["pretrain", "some/data-v0", "--name", "rep"],
    ["finetune", "rep", "--env", "Hopper-v5"],
    ["baseline", "ideal", "--env", "Hopper-v5"],
]
USAGE = [
    *[([*stage, "--device", "tpu"], "unknown device 'tpu'") for stage in STAGES],
    *[([*stage, "--config", BAD_TOML], "is not valid TOML") for stage in STAGES],
    (["finetune", "rep", "--env", "Hopper-v5", "--algo", "sac"], "algo 'sac' is unknown"),
    (["baseline", "ideal", "--env", "Hopper-v5", "--algo", "sac"], "algo 'sac' is unknown"),
    (["pretrain", "some/data-v0", "--name", "rep", "--reduction", "max"], "'max' is not one of sum, mean"),
    (["finetune", "rep", "--schedule", "often"], "bad schedule 'often'"),
    (["collect", "Hopper-v5", "--steps", "9", "--dataset-id", "cc/x-v0", "--config", BAD_TOML], "TOML"),
    (["evaluate", "pol", "--episodes", "0"], "must be at least 1"),
    (["finetune", "rep", "--steps", "0"], "Invalid value for '--steps': must be at least 1"),
    (["collect", "Hopper-v5", "--steps", "0", "--dataset-id", "cc/x-v0"], "Invalid value for '--steps'"),
    (["frobnicate"], "No such command"),
]
DATA = [
    (["evaluate", "missing-policy"], "no artifact named 'missing-policy'"),
    (["finetune", "missing-rep", "--env", "Hopper-v5"], "no artifact named 'missing-rep'"),
    (["pretrain", "no/such-v0", "--name", "rep", "--steps", "1"], "unknown dataset 'no/such-v0'"),
    (["artifacts", "show", "nope:v3"], "no artifact named 'nope'"),
]


def one_line(output: str) -> str:
    lines = [line for line in output.splitlines() if line.strip()]
    assert len(lines) == 1, output
    return lines[0]


@pytest.mark.parametrize(("args", "says"), USAGE)
def test_usage_and_config_mistakes_exit_2(args: list[str], says: str, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / BAD_TOML).write_text("steps = [\n")
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    line = one_line(result.output)
    assert line.startswith("marskit: usage error: ") and says in line
    assert "env var" not in line


@pytest.mark.parametrize(("args", "says"), DATA)
def test_data_and_ref_errors_exit_1(args: list[str], says: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 1, result.output
    line = one_line(result.output)
    assert line.startswith("marskit: error: ") and says in line


@pytest.mark.skipif(torch.cuda.is_available(), reason="needs a machine without CUDA")
@pytest.mark.parametrize("stage", [*STAGES, ["evaluate", "pol"]])
def test_cuda_without_a_gpu_is_a_usage_error_in_every_stage(stage: list[str]) -> None:
    result = runner.invoke(app, [*stage, "--device", "cuda"])
    assert result.exit_code == 2, result.output
    assert "no CUDA device is available" in one_line(result.output)


def test_version_and_argument_help() -> None:
    assert runner.invoke(app, ["--version"]).output.startswith("marskit 0.")
    shown = runner.invoke(app, ["baseline", "--help"], env={"COLUMNS": "200"})
    assert "ideal (TD3 observing every step), frameskip or advance." in shown.output


def test_the_resume_command_is_the_stage_and_its_run_id() -> None:
    import typer

    from marskit_cli.app import resume_command

    root = typer.main.get_command(app)
    argv = ["--threads", "2", "pretrain", "some/data-v0", "--name", "rep", "--steps", "9"]
    assert resume_command(argv, "RUN", root, "pretrain") == "marskit --threads 2 pretrain --resume RUN"
    argv = ["baseline", "frameskip", "--env", "Hopper-v5", "--resume", "OLD"]
    assert resume_command(argv, "RUN", root, "finetune") == "marskit baseline frameskip --resume RUN"
    assert resume_command(["quickstart"], "RUN", root, "finetune") == "marskit finetune --resume RUN"
