"""The local backend end to end on tiny real trials: records as they finish, a failure that does not
stop the sweep, skipping on a rerun, and an interrupted trial resuming from its checkpoint."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit.core.config import config_from_dict
from marskit.errors import RunError
from marskit.finetune import FinetuneConfig, finetune
from marskit.sweep import LocalBackend, plan_sweep, run_sweep, spec_from_dict
from marskit.sweep.report import read_records
from marskit.sweep.worker import execute, latest_run
from marskit_cli.main import app
from tests.sweep.helpers import tiny_spec, write_toml


@pytest.mark.slow
def test_local_sweep_records_a_failure_without_stopping_and_skips_on_rerun(tmp_path) -> None:
    # the mars trial's dataset is collected by a policy that does not exist: its collect fails
    # twice (retried once), the representation and the mars trial are recorded failed, and the
    # frameskip trials still run
    values = tiny_spec(seeds=[0, 1])
    values["pretrain"] = {**values["pretrain"], "dataset_policy": "no-such-policy:v1"}
    spec = spec_from_dict(values)
    out = tmp_path / "out"
    seen = []
    result = run_sweep(spec, out, LocalBackend(2), on_progress=lambda p: seen.append((p.finished, p.failed)))
    records = read_records(out)
    assert sorted((r["method"], r["seed"], r["status"]) for r in records.values()) == [
        ("frameskip", 0, "ok"),
        ("frameskip", 1, "ok"),
        ("mars", 0, "failed"),
        ("mars", 1, "failed"),
    ]
    failed = next(r for r in records.values() if r["status"] == "failed")
    assert "its input" in failed["error"] and "no-such-policy" in failed["error"]
    ok = [r for r in records.values() if r["status"] == "ok"]
    for record in ok:
        assert (
            ArtifactStore().load(record["policy"], kind="policy").manifest["config"]["seed"] == record["seed"]
        )
        assert record["curve"] and record["best_return"] >= record["final_return"]
    assert (2, 2) in seen  # results were counted as they arrived
    tables = (out / "results.md").read_text()
    assert "| TD3-frameskip | 2 |" in tables and "## failed trials" in tables
    assert (out / "curves.png").stat().st_size > 0 and result.progress.failed == 2

    # a rerun (here through the command) skips every finished trial: no worker starts
    file = write_toml(tmp_path / "again.toml", tiny_spec(seeds=[0, 1], methods=["frameskip"]))
    again = CliRunner().invoke(app, ["sweep", str(file), "--out", str(out)])
    assert again.exit_code == 0, again.output
    assert (
        "0 trials run, 2 already done, 0 failed" in again.output and "| TD3-frameskip | 2 |" in again.output
    )
    assert all(json.loads(line) for line in (out / "results.jsonl").read_text().splitlines())


@pytest.mark.slow
def test_an_interrupted_trial_resumes_from_its_checkpoint(tmp_path) -> None:
    spec = spec_from_dict(tiny_spec(methods=["frameskip"]))
    trial = plan_sweep(spec).trials[0]

    def stop(done: int, total: int, metrics: dict) -> None:
        if done >= 250:
            raise KeyboardInterrupt  # what Ctrl-C does in a worker

    config = config_from_dict(FinetuneConfig, trial.params["config"])
    with pytest.raises(RunError, match="interrupted"):
        finetune(None, config, name=trial.name, device="cpu", progress=stop)
    interrupted = latest_run("finetune", trial.name)
    outcome = execute(trial)
    assert outcome["status"] == "ok" and outcome["record"]["resumed_from"] == interrupted
    assert latest_run("finetune", trial.name) is None  # finished: never resumed again
