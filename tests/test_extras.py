"""Optional dependencies: without one, a command says which extra to install, in one line."""

from __future__ import annotations

import logging
import sys

import pytest
from typer.testing import CliRunner

from marskit.core.runs import Run, _warn_no_tensorboard
from marskit.envs import make
from marskit.errors import MarskitError
from marskit_cli.main import app


def missing(monkeypatch: pytest.MonkeyPatch, *modules: str) -> None:
    for module in modules:
        monkeypatch.setitem(sys.modules, module, None)  # `import module` now raises ImportError


def test_a_pointmaze_id_without_the_maze_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    missing(monkeypatch, "gymnasium_robotics")
    monkeypatch.setattr(make, "_registered", False)
    with pytest.raises(MarskitError, match=r'pip install "marskit\[maze\]"'):
        make.make_env("PointMaze_UMaze-v3")
    assert make.make_env("Hopper-v5").observation_space.shape == (11,)  # the MuJoCo envs need no extra


def test_plot_without_matplotlib_names_the_plot_extra(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    missing(monkeypatch, "matplotlib", "matplotlib.pyplot")
    from marskit.plots import Curve, plot_curves

    with pytest.raises(MarskitError, match=r'pip install "marskit\[plot\]"'):
        plot_curves([Curve("x", [0, 1], [0, 1], [0, 0], 1)], "t", tmp_path / "x.png")


def test_runs_without_tensorboard_log_csv_and_warn_once(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    missing(monkeypatch, "torch.utils.tensorboard")
    _warn_no_tensorboard.cache_clear()
    run = Run.create("pretrain", "x", {})
    with caplog.at_level(logging.WARNING, logger="marskit.core.runs"):
        run.log("train", 1, {"loss": 1.0})
        run.log("train", 2, {"loss": 0.5})
    _warn_no_tensorboard.cache_clear()
    assert [row["loss"] for row in run.read_log("train")] == [1.0, 0.5]
    assert not (run.path / "tensorboard").exists()
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1 and 'pip install "marskit[tensorboard]"' in warnings[0]


def test_cli_collect_of_a_maze_without_the_extra_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    missing(monkeypatch, "gymnasium_robotics")
    monkeypatch.setattr(make, "_registered", False)
    result = CliRunner().invoke(
        app, ["collect", "PointMaze_UMaze-v3", "--steps", "10", "--dataset-id", "tests/maze-v0"]
    )
    assert result.exit_code == 1
    assert result.output.strip() == (
        'marskit: error: PointMaze_UMaze-v3 is a gymnasium-robotics env: pip install "marskit[maze]"'
    )
