"""What runs on a worker: one task against the current store, and the scratch-store form for remote nodes.

`execute` never raises: it returns an outcome (a JSON-ready dict) with status "ok", "failed" or
"interrupted", so a failed trial is a record, not a crashed sweep.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import shutil
import signal
import socket
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from marskit.sweep.plan import Task

log = logging.getLogger(__name__)
_state = {"running": False, "interrupted": False}


def execute(task: Task, device: str = "cpu") -> dict[str, Any]:
    """Run `task` in the store that MARSKIT_HOME and MINARI_DATASETS_PATH point at."""
    import torch

    torch.set_num_threads(1)  # small networks: one thread per task, tasks side by side
    started = time.perf_counter()
    _state.update(running=True, interrupted=False)
    # where and when it ran: which node of a cluster, and the idle time between a worker's tasks
    worker = f"{socket.gethostname()}:{os.getpid()}"
    outcome: dict[str, Any] = {
        "name": task.name,
        "kind": task.kind,
        "worker": worker,
        "started_at": time.time(),
    }
    try:
        outcome.update(_RUNNERS[task.kind](task, device), status="ok")
    except KeyboardInterrupt:
        outcome["status"] = "interrupted"
    except Exception as exc:
        # finetune turns a Ctrl-C into a RunError that names the run to resume
        outcome["status"] = "interrupted" if _state["interrupted"] else "failed"
        outcome["error"] = " ".join(f"{type(exc).__name__}: {exc}".split())
    finally:
        _state["running"] = False
    outcome["wall_seconds"] = time.perf_counter() - started
    return outcome


def interruptible_worker() -> None:
    """Pool initializer: Ctrl-C interrupts a running task (it keeps its checkpoint); idle, it is ignored."""

    def handler(signum: int, frame: Any) -> None:
        if _state["running"] and not _state["interrupted"]:
            _state["interrupted"] = True
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)


def latest_run(stage: str, name: str) -> str | None:
    """The newest unfinished run of `name` with a checkpoint: an interrupted task resumes from it."""
    from marskit.core.home import runs_root
    from marskit.core.runs import CHECKPOINT, RESULT

    root = runs_root()
    if not root.is_dir():
        return None
    found = [
        p for p in root.glob(f"{stage}-{name}-*") if (p / CHECKPOINT).is_dir() and not (p / RESULT).is_file()
    ]
    return max(found, key=lambda p: p.stat().st_mtime).name if found else None


def _collect(task: Task, device: str) -> dict[str, Any]:
    from marskit.data import ids
    from marskit.data.collect import collect

    params = task.params
    if not ids.exists(task.name):
        collect(
            params["env_id"],
            params["policy"],
            steps=params["steps"],
            episodes=None,
            seed=params["seed"],
            dataset_id=task.name,
        )
    return {"outputs": [["dataset", task.name]]}


def _pretrain(task: Task, device: str) -> dict[str, Any]:
    from marskit.core.config import config_from_dict
    from marskit.representation import RepresentationConfig, pretrain

    resume = None if task.fresh else latest_run("pretrain", task.name)
    if resume is not None:  # a resumed run keeps its own config, name and dataset
        artifact = pretrain(None, resume=resume, device=device)
    else:
        config = config_from_dict(RepresentationConfig, task.params["config"])
        artifact = pretrain(task.params["dataset"], config, name=task.name, device=device)
    return {"outputs": [["artifact", artifact.ref]], "resumed_from": resume}


def _finetune(task: Task, device: str) -> dict[str, Any]:
    from marskit.core.config import config_from_dict
    from marskit.finetune import FinetuneConfig, finetune

    resume = None if task.fresh else latest_run("finetune", task.name)
    if resume is not None:  # a resumed run keeps its own config, name and representation version
        result = finetune(None, resume=resume, device=device)
    else:
        config = config_from_dict(FinetuneConfig, task.params["config"])
        result = finetune(task.params["representation"], config, name=task.name, device=device)
    curve = [(int(row["step"]), row["return_mean"]) for row in result.run.read_log("eval")]
    final = result.evaluation.mean_return
    record = {
        **task.params["record"],
        "trial": task.name,
        "policy": result.artifact.ref,
        "run": result.run.id,
        "resumed_from": resume,
        "final_return": final,
        "best_return": max([final, *(value for _, value in curve)]),
        "curve": curve,
        "env_steps_per_second": result.env_steps_per_second,
    }
    return {"outputs": [["artifact", result.artifact.ref]], "record": record}


_RUNNERS = {"collect": _collect, "pretrain": _pretrain, "finetune": _finetune}


def execute_in_scratch(
    task: Task, device: str, inputs: bytes | None, scratch: str | None = None
) -> tuple[dict[str, Any], bytes | None]:
    """A task on a node that shares no filesystem with the driver.

    Its own store (`SCRATCH/TASK/home` and `.../minari`) receives the packed inputs; its outputs go
    back as a packed, hash-verified archive. The folder stays until the task succeeds, so an
    interrupted task that lands on the same node again resumes from its checkpoint.
    """
    from marskit.archive import pack_bytes, unpack

    base = Path(
        scratch or os.environ.get("MARSKIT_SCRATCH") or Path(tempfile.gettempdir()) / "marskit-scratch"
    )
    folder = base / re.sub(r"[^A-Za-z0-9._-]+", "_", task.name)
    with _environment(MARSKIT_HOME=folder / "home", MINARI_DATASETS_PATH=folder / "minari"):
        try:
            if inputs:
                unpack(inputs)
        except Exception as exc:
            return {
                "name": task.name,
                "kind": task.kind,
                "status": "failed",
                "error": f"inputs did not arrive intact: {exc}",
                "wall_seconds": 0.0,
            }, None
        outcome = execute(task, device)
        if outcome["status"] != "ok":
            return outcome, None
        refs = [ref for kind, ref in outcome["outputs"] if kind == "artifact"]
        datasets = [ref for kind, ref in outcome["outputs"] if kind == "dataset"]
        packed, _ = pack_bytes(refs, datasets=datasets)
    shutil.rmtree(folder, ignore_errors=True)
    return outcome, packed


@contextlib.contextmanager
def _environment(**values: Path) -> Iterator[None]:
    """Point the stores at the scratch folder for one task (a Ray worker runs one task at a time)."""
    old = {key: os.environ.get(key) for key in values}
    os.environ.update({key: str(value) for key, value in values.items()})
    try:
        yield
    finally:
        for key, value in old.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
