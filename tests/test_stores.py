"""The stores are checked early and never hidden: status of every version, umask modes, stale staging."""

from __future__ import annotations

import json
import os
import socket
import stat
import subprocess
import sys
from pathlib import Path

import torch
from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit.core.checkpoint import save_state
from marskit_cli.main import app
from tests.data.helpers import hopper

runner = CliRunner()


def save(name: str) -> Path:
    return (
        ArtifactStore()
        .save(kind="representation", name=name, tensors={"w": torch.zeros(2)}, model_config={}, config={})
        .path
    )


def test_list_shows_every_version_with_its_status_and_verify_exits_1() -> None:
    healthy, bad_manifest, bad_model = save("good"), save("broken"), save("tampered")
    (bad_manifest / "manifest.json").write_text("{not json")
    with open(bad_model / "model.safetensors", "ab") as handle:
        handle.write(b"x")
    listed = runner.invoke(app, ["artifacts", "list", "--json"])
    assert listed.exit_code == 0, listed.output
    status = {r["ref"]: r["status"] for r in json.loads(listed.output)}
    assert status["good:v1"] == "ok"
    assert status["broken:v1"].startswith("corrupt: ") and "not valid JSON" in status["broken:v1"]
    assert status["tampered:v1"].startswith("corrupt: ") and "sha256 mismatch" in status["tampered:v1"]
    table = runner.invoke(app, ["artifacts", "list"])
    assert "broken:v1" in table.output and "corrupt" in table.output
    everything = runner.invoke(app, ["artifacts", "verify"])
    assert everything.exit_code == 1
    assert "2 of 3 artifact versions are corrupt: broken:v1, tampered:v1" in everything.output
    assert runner.invoke(app, ["artifacts", "verify", "good"]).exit_code == 0
    assert runner.invoke(app, ["artifacts", "verify", str(bad_model)]).exit_code == 1
    assert healthy.is_dir()


def test_marskit_home_that_is_a_file_is_an_error(tmp_path: Path, monkeypatch) -> None:
    home = tmp_path / "home-file"
    home.write_text("")
    monkeypatch.setenv("MARSKIT_HOME", str(home))
    result = runner.invoke(app, ["artifacts", "list"])
    assert result.exit_code == 2
    assert f"MARSKIT_HOME={home} is not a folder" in result.output


def test_collect_checks_the_minari_store_before_collecting(monkeypatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", "/proc/self")  # a folder nobody, not even root, can write
    result = runner.invoke(app, ["collect", "Hopper-v5", "--steps", "50", "--dataset-id", "st/h-v0"])
    assert result.exit_code == 1
    assert "collecting" not in result.output
    assert "Minari's store /proc/self is not writable" in result.output


def modes(root: Path) -> set[tuple[str, int]]:
    return {("dir" if p.is_dir() else "file", stat.S_IMODE(p.stat().st_mode)) for p in root.rglob("*")}


def test_artifacts_datasets_and_checkpoints_respect_the_umask(isolated_home: Path) -> None:
    old = os.umask(0o027)
    try:
        artifact = save("shared")
        hopper("st/shared-v0", steps=30)
        save_state(isolated_home / "run" / "checkpoint", {"step": 3, "w": torch.zeros(2)})
    finally:
        os.umask(old)
    assert modes(artifact.parent) == {("dir", 0o750), ("file", 0o640)}
    assert modes(isolated_home / "run") == {("dir", 0o750), ("file", 0o640)}
    assert modes(isolated_home / "minari" / "st") == {("dir", 0o750), ("file", 0o640)}


def test_stale_staging_folders_are_cleaned_on_the_next_write(isolated_home: Path) -> None:
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    store = isolated_home / "minari"
    store.mkdir()
    host = socket.gethostname()
    stale = store / f".marskit-staging-{dead.pid}@{host}-abcd1234"
    live = store / f".marskit-staging-{os.getpid()}@{host}-efgh5678"
    elsewhere = store / f".marskit-staging-{dead.pid}@another-host-ijkl9012"
    for folder in (stale, live, elsewhere):
        (folder / "st").mkdir(parents=True)
    hopper("st/after-v0", steps=20)
    assert not stale.exists()
    assert live.exists() and elsewhere.exists()  # a running writer, or one this host cannot see


FAILING_WRITE = """
import resource, signal, sys, torch
from marskit.artifacts import ArtifactStore
from marskit.data.collect import collect
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
resource.setrlimit(resource.RLIMIT_FSIZE, (64_000, 64_000))  # like a disk that fills up
writes = {
    "artifact": lambda: ArtifactStore().save(
        kind="x", name="big", tensors={"w": torch.zeros(40_000)}, model_config={}, config={}
    ),
    "dataset": lambda: collect(
        "Hopper-v5", "random", steps=5_000, episodes=None, seed=0, dataset_id="st/full-v0"
    ),
}
try:
    writes[sys.argv[1]]()
except Exception as exc:
    print(type(exc).__name__, flush=True)
"""


def test_a_write_that_fails_midway_leaves_nothing_half_written(isolated_home: Path) -> None:
    artifact = subprocess.run(
        [sys.executable, "-c", FAILING_WRITE, "artifact"], capture_output=True, text=True
    )
    assert artifact.stdout.split() == ["SafetensorError"], artifact.stderr
    assert not [p for p in isolated_home.rglob("*") if p.is_file() or p.name.startswith(".")]
    # HDF5 may abort the process on a failed write (exit 139) instead of raising: either way no
    # dataset appears, and the staging folder of the dead writer goes with the next write
    dataset = subprocess.run([sys.executable, "-c", FAILING_WRITE, "dataset"], capture_output=True, text=True)
    assert dataset.stdout.split() == ["RuntimeError"] or dataset.returncode < 0, dataset.stderr
    store = isolated_home / "minari"
    assert not (store / "st" / "full-v0").exists()
    hopper("st/after-v0", steps=20)
    assert [p.name for p in store.iterdir() if p.name.startswith(".")] == []
