"""The local backend: a pool of spawned processes on this machine, each running one task at a time.

Workers are reused between tasks (torch and MuJoCo are imported once per worker, not per trial)
and share the driver's store, so nothing needs packing. A worker that dies (out of memory, a
segfault) fails only the tasks it held: the pool is made again and they are retried.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
from concurrent import futures
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from marskit.errors import ConfigError
from marskit.sweep.plan import Task
from marskit.sweep.worker import execute, interruptible_worker

INTERRUPT_GRACE_SECONDS = 30.0
# one thread per worker for the numerical libraries too (Ray sets the same for its workers): with
# their default of one thread per core, two workers on two cores ran each trial 3x slower
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class LocalBackend:
    """`workers` processes (one per core is the usual choice) from the spawn context."""

    def __init__(self, workers: int = 2) -> None:
        if workers < 1:
            raise ConfigError(f"workers must be at least 1, got {workers}")
        self.slots = workers
        self._pool: futures.ProcessPoolExecutor | None = None
        self._environ: dict[str, str | None] = {}

    def start(self) -> None:
        # workers are spawned on demand while the pool is open and copy the environment then
        self._environ = {key: os.environ.get(key) for key in ONE_THREAD}
        for key, value in ONE_THREAD.items():
            os.environ.setdefault(key, value)
        self._pool = futures.ProcessPoolExecutor(
            self.slots, mp_context=mp.get_context("spawn"), initializer=interruptible_worker
        )

    def submit(self, task: Task, device: str) -> futures.Future:
        assert self._pool is not None, "start() the backend first"
        return self._pool.submit(execute, task, device)

    def wait(self, handles: list[Any], timeout: float) -> list[tuple[Any, dict[str, Any]]]:
        done, _ = futures.wait(handles, timeout=timeout, return_when=futures.FIRST_COMPLETED)
        finished = []
        for future in done:
            try:
                finished.append((future, future.result()))
            except BrokenProcessPool as exc:
                finished.append((future, {"status": "failed", "error": f"worker process died ({exc})"}))
        if any(outcome.get("error", "").startswith("worker process died") for _, outcome in finished):
            self.close()
            self.start()
        return finished

    def interrupt(self, handles: list[Any]) -> None:
        """Ctrl-C reaches the workers too in a terminal; signal them anyway, then let them checkpoint."""
        processes = getattr(self._pool, "_processes", None) or {}
        for pid in list(processes):
            try:
                os.kill(pid, signal.SIGINT)
            except ProcessLookupError:
                continue
        futures.wait(handles, timeout=INTERRUPT_GRACE_SECONDS)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        for key, value in self._environ.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        self._environ = {}
