"""The CLI's error policy: exit 0 / 1 / 2, one line, no traceback unless --debug."""

from __future__ import annotations

import subprocess
import sys

import torch
from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit_cli.main import app

runner = CliRunner()


def test_help_and_unknown_command() -> None:
    assert runner.invoke(app, ["--help"]).exit_code == 0
    result = runner.invoke(app, ["frobnicate"])
    assert result.exit_code == 2
    assert "No such command" in result.output
    assert "Traceback" not in result.output


def test_marskit_error_is_one_line_exit_1() -> None:
    result = runner.invoke(app, ["artifacts", "show", "missing:v2"])
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert lines == [
        f"marskit: error: no artifact named 'missing' in {ArtifactStore().root} (artifacts: none)"
    ]


def test_artifacts_list_show_lineage() -> None:
    store = ArtifactStore()
    parent = store.save(
        kind="representation",
        name="rep",
        tensors={"w": torch.zeros(1)},
        model_config={},
        config={},
        environment={"id": "Hopper-v5"},
        parents=[{"type": "dataset", "id": "d/x-v0", "fingerprint": "f" * 64}],
    )
    store.save(
        kind="policy",
        name="pol",
        tensors={"w": torch.zeros(1)},
        model_config={},
        config={},
        environment={"id": "Hopper-v5"},
        parents=[parent.as_parent()],
    )
    listed = runner.invoke(app, ["artifacts", "list"])
    assert listed.exit_code == 0 and "pol:v1" in listed.output and "rep:v1" in listed.output
    shown = runner.invoke(app, ["artifacts", "show", "pol"])
    assert shown.exit_code == 0 and '"kind": "policy"' in shown.output
    lineage = runner.invoke(app, ["artifacts", "lineage", "pol:v1"])
    assert lineage.exit_code == 0
    assert lineage.output.index("pol:v1") < lineage.output.index("rep:v1") < lineage.output.index("d/x-v0")


def test_python_dash_m_and_debug_traceback() -> None:
    plain = subprocess.run(
        [sys.executable, "-m", "marskit", "artifacts", "show", "nope"], capture_output=True, text=True
    )
    assert plain.returncode == 1 and "Traceback" not in plain.stderr
    debug = subprocess.run(
        [sys.executable, "-m", "marskit", "--debug", "artifacts", "show", "nope"],
        capture_output=True,
        text=True,
    )
    assert debug.returncode == 1 and "Traceback" in debug.stderr


def test_import_marskit_does_not_import_the_cli() -> None:
    code = "import sys, marskit; print(any(m.startswith(('marskit_cli', 'typer')) for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "False"
