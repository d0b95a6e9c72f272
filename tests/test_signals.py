"""SIGINT and SIGTERM end every command with 130 / 143 and one line; workers die with their parent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from marskit.data.workers import WorkerCrashed, run_workers
from tests.data.helpers import hopper
from tests.sweep.helpers import tiny_spec, write_toml

pytestmark = pytest.mark.slow
PARALLEL_COLLECT = (
    "collect",
    "Hopper-v5",
    "--steps",
    "5000000",
    "--num-envs",
    "2",
    "--dataset-id",
    "s2/p-v0",
)


def start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "marskit", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(condition, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def descendants(pid: int) -> set[int]:
    """Every live process below `pid`, read from /proc."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                children.setdefault(int(fields[1]), []).append(int(entry.name))
    found, frontier = set(), [pid]
    while frontier:
        for child in children.get(frontier.pop(), []):
            found.add(child)
            frontier.append(child)
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def stderr_line(process: subprocess.Popen) -> str:
    return [line for line in process.stderr.read().splitlines() if line.startswith("marskit:")][-1]


def running_workers(process: subprocess.Popen) -> set[int]:
    """The fork server and the two workers below a `collect --num-envs 2`, once they all run."""

    def started() -> bool:
        assert process.poll() is None, process.stderr.read()
        return len([p for p in descendants(process.pid) if alive(p)]) >= 4  # and the tracker

    wait_for(started)
    time.sleep(1.0)
    return descendants(process.pid)


def test_collect_and_its_workers_stop_on_sigterm_and_die_with_a_killed_parent(isolated_home: Path) -> None:
    # Two collections at once (one start-up's wait): one is terminated, the other killed with -9.
    terminated = start(*PARALLEL_COLLECT, "--dataset-id", "s2/t-v0")
    killed = start(*PARALLEL_COLLECT, "--dataset-id", "s2/k-v0")
    workers = running_workers(terminated), running_workers(killed)
    started = time.monotonic()
    terminated.send_signal(signal.SIGTERM)
    os.kill(killed.pid, signal.SIGKILL)
    assert terminated.wait(30) == 143
    assert time.monotonic() - started < 5
    assert stderr_line(terminated) == (
        "marskit: interrupted by SIGTERM; nothing was saved and nothing half-written was left"
    )
    killed.wait(10)
    wait_for(lambda: not any(alive(p) for p in workers[0] | workers[1]), timeout=5)
    assert not list((isolated_home / "minari").rglob("*.hdf5"))  # nor in a hidden staging folder


def test_sigint_stops_pretrain_with_130_and_the_command_that_resumes(isolated_home: Path) -> None:
    hopper("sig/hop-v0", steps=400)
    config = isolated_home / "quick.toml"
    config.write_text("eval_interval = 5\ncheckpoint_interval = 10\n")
    args = ["pretrain", "sig/hop-v0", "--name", "rep", "--steps", "100000", "--hidden", "8"]
    process = start(*args, "--config", str(config))
    runs = isolated_home / "marskit-home" / "runs"
    wait_for(lambda: any(runs.glob("*/checkpoint/state.json")))
    process.send_signal(signal.SIGINT)
    assert process.wait(30) == 130
    run = next(runs.iterdir()).name
    line = stderr_line(process)
    assert line == (
        f"marskit: interrupted by SIGINT; run {run} keeps its last checkpoint; continue with: "
        f"marskit pretrain --resume {run}"
    )
    assert not list((isolated_home / "marskit-home").glob("artifacts/**/*.safetensors"))


def failing_worker(report) -> None:
    raise ValueError("no such thing")


def test_a_worker_crash_is_reported_with_its_error() -> None:
    import multiprocessing

    with pytest.raises(WorkerCrashed, match=r"worker 0 crashed: ValueError: no such thing"):
        run_workers(multiprocessing.get_context("forkserver"), failing_worker, [()], lambda i, v: None)


def test_sigterm_stops_a_sweep_with_143_and_the_command_that_continues(isolated_home: Path) -> None:
    spec = tiny_spec(methods=["frameskip"], steps=1_000_000)
    spec["finetune"]["checkpoint_every"] = 1000
    path = write_toml(isolated_home / "long.toml", spec)
    out = isolated_home / "out"
    process = start("sweep", str(path), "--workers", "1", "--out", str(out))
    runs = isolated_home / "marskit-home" / "runs"
    wait_for(lambda: any(runs.glob("*/checkpoint/state.json")), timeout=120)
    process.send_signal(signal.SIGTERM)
    assert process.wait(60) == 143
    line = stderr_line(process)
    assert line.startswith("marskit: interrupted: 0 of 1 trials finished, 1 stopped at their last checkpoint")
    assert line.endswith(f"marskit sweep {path} --out {out}")
