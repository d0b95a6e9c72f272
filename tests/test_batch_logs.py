"""Logs for batch jobs: plain progress lines at a steady pace, and what made each run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from marskit.core.provenance import run_provenance
from marskit.core.runs import Run
from marskit_cli.common import PlainProgress

MARSKIT = Path(sys.executable).parent / "marskit"


def test_plain_progress_prints_every_5_percent_or_10_seconds() -> None:
    lines: list[str] = []
    now = [0.0]
    progress = PlainProgress("collect", "steps", lines.append, clock=lambda: now[0])
    for done in range(0, 1001, 10):  # 10 steps per second: 5% (50 steps) comes first
        now[0] = done / 10
        progress(done, 1000, {"loss": 0.5})
    assert len(lines) == 21  # the first report, then every 50 steps up to 1000
    assert lines[1] == "collect: 50/1,000 steps (5%)  10 steps/s  ETA 0:01:35  loss 0.5"
    assert lines[-1].startswith("collect: 1,000/1,000 steps (100%)")

    slow: list[str] = []
    progress = PlainProgress("finetune", "env steps", slow.append, clock=lambda: now[0])
    for done in range(0, 100):  # one step per second over a 100k budget: time comes first
        now[0] = float(done)
        progress(done, 100_000, {})
    assert [line.split(":")[1].split("/")[0].strip() for line in slow] == [
        "0",
        "10",
        "20",
        "30",
        "40",
        "50",
        "60",
        "70",
        "80",
        "90",
    ]


def test_runs_record_version_command_and_commit(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "argv", ["marskit", "pretrain", "data/x-v0", "--name", "a b"])
    recorded = Run.create("pretrain", "x", {"steps": 1}).recorded()["code"]
    assert recorded["command"] == "marskit pretrain data/x-v0 --name 'a b'"
    assert recorded["marskit_version"] == run_provenance()["marskit_version"]
    git = recorded["git"]
    if (Path(__file__).resolve().parents[1] / ".git").exists():  # a checkout (worktrees have a .git file)
        assert len(git["commit"]) == 40 and isinstance(git["dirty"], bool)


@pytest.mark.slow
def test_a_finetune_with_its_output_in_a_file_logs_progress_while_it_runs(tmp_path: Path) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text("learning_starts = 1000\neval_every = 100000\neval_episodes = 1\nbuffer_size = 10000\n")
    log = tmp_path / "job.log"
    command = [str(MARSKIT), "baseline", "frameskip", "--env", "Hopper-v5", "--schedule", "constant:4"]
    command += ["--steps", "1200", "--config", str(config), "--name", "batch"]
    with open(log, "w") as out:
        job = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, env=os.environ.copy())
        started = time.monotonic()
        try:
            while "frameskip-td3: " not in log.read_text() and job.poll() is None:
                time.sleep(0.1)
            first_line_after = time.monotonic() - started
            assert job.poll() is None, f"no progress line before the job ended:\n{log.read_text()}"
            assert first_line_after < 30
            assert job.wait(timeout=120) == 0, log.read_text()
        finally:
            job.kill()
    lines = [line for line in log.read_text().splitlines() if line.startswith("frameskip-td3: ")]
    assert len(lines) >= 3 and "env steps/s" in lines[1] and "ETA" in lines[1]
    assert lines[-1].startswith("frameskip-td3: 1,200/1,200 env steps (100%)")
    runs = list((Path(os.environ["MARSKIT_HOME"]) / "runs").iterdir())
    code = json.loads((runs[0] / "config.json").read_text())["code"]
    assert code["command"].endswith("--name batch") and "baseline frameskip" in code["command"]
