"""User mistakes get a one-line message naming the input and what to do, never 'unexpected ...'."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from marskit.data import ids
from marskit_cli.main import app
from tests.data.helpers import hopper

runner = CliRunner()
HUGE = "100000000000000000000"


def d4rl_file(path: Path, rows: int = 30, actions=None) -> Path:
    with h5py.File(path, "w") as handle:
        handle["observations"] = np.random.default_rng(0).normal(size=(rows, 11))
        handle["actions"] = np.zeros((rows, 3)) if actions is None else actions
        handle["rewards"] = np.zeros(rows)
        handle["terminals"] = np.zeros(rows)
        handle["timeouts"] = np.zeros(rows)
    return path


def cases(tmp: Path) -> list[tuple[list[str], int, str]]:
    latin = tmp / "latin.toml"
    latin.write_bytes("name = 'caf\xe9'\n".encode("latin-1"))
    trace = tmp / "latin.trace"
    trace.write_bytes(b"3 4 \xe9\n")
    (tmp / "afile").write_text("")
    import_ = ["datasets", "import-d4rl", "--env", "Hopper-v5"]
    return [
        ([*import_, str(d4rl_file(tmp / "zero.hdf5", rows=0)), "--dataset-id", "ue/a-v0"],
         1, "zero.hdf5 holds no steps (its arrays have 0 rows)"),
        ([*import_, str(d4rl_file(tmp / "s.hdf5", actions=np.array([b"a"] * 30))), "--dataset-id", "ue/a-v0"],
         1, "s.hdf5: 'actions' holds |S1 values, not numbers"),
        (["pretrain", "ue/h-v0", "--name", "r", "--config", str(latin)], 2,
         f"config file {latin} is not UTF-8 text"),
        (["baseline", "frameskip", "--env", "Hopper-v5", "--schedule", f"trace:{trace}"], 2,
         f"trace file '{trace}' is not UTF-8 text"),
        (["pretrain", "ue/h-v0", "--name", "r", "--interval", HUGE], 2, "interval must be at most 10,000"),
        (["baseline", "frameskip", "--env", "Hopper-v5", "--schedule", f"constant:{HUGE}"], 2,
         "constant interval c must be at most 10,000 steps"),
        (["datasets", "show", "ue/h-v0", "--interval", HUGE], 2, "Invalid value for '--interval'"),
        (["collect", "Hopper-v5", "--policy", "waypoint", "--steps", "9", "--dataset-id", "ue/w-v0"], 1,
         "--policy waypoint steers a PointMaze_* environment (e.g. PointMaze_Medium-v3), not Hopper-v5"),
        (["datasets", "show", str(tmp / "afile")], 1, "is a file, not a dataset id or a Minari dataset"),
        (["plot", "some-run", "--out", str(tmp / "afile" / "x.png")], 2,
         f"--out {tmp / 'afile' / 'x.png'} cannot be written: {tmp / 'afile'} is a file, not a folder"),
    ]  # fmt: skip


def test_each_mistake_gets_a_specific_line(tmp_path: Path) -> None:
    hopper("ue/h-v0", steps=60)
    for args, code, says in cases(tmp_path):
        result = runner.invoke(app, args)
        lines = [line for line in result.output.splitlines() if line.strip()]
        assert result.exit_code == code, (args, result.output)
        assert len(lines) == 1 and says in lines[0], (args, result.output)
        assert "unexpected" not in lines[0]


def test_minari_store_that_is_a_file(tmp_path: Path, monkeypatch) -> None:
    (tmp_path / "store-file").write_text("")
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "store-file"))
    result = runner.invoke(app, ["datasets", "list"])
    assert result.exit_code == 2
    assert f"MINARI_DATASETS_PATH={tmp_path / 'store-file'} is not a folder" in result.output


def test_out_of_bounds_d4rl_actions_are_refused_unless_clipped_and_recorded(tmp_path: Path) -> None:
    wide = d4rl_file(tmp_path / "wide.hdf5", actions=np.full((30, 3), 1.5))
    args = ["datasets", "import-d4rl", str(wide), "--env", "Hopper-v5", "--dataset-id", "ue/wide-v0"]
    refused = runner.invoke(app, args)
    assert refused.exit_code == 1
    assert "87 action values in 29 steps lie outside the action bounds" in refused.output
    assert not ids.exists("ue/wide-v0")
    clipped = runner.invoke(app, [*args, "--clip-actions"])
    assert clipped.exit_code == 0, clipped.output
    data = ids.dataset_folder("ue/wide-v0") / "data"
    metadata = json.loads((data / "metadata.json").read_text())
    assert metadata["clipped_actions"] == 87 and metadata["clipped_steps"] == 29
    with h5py.File(data / "main_data.hdf5") as handle:
        assert np.max(handle["episode_0/actions"][()]) == pytest.approx(1.0)
