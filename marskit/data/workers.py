"""Worker processes that live and die with their parent.

`run_workers` starts one process per task and collects their results in task order. Each worker
ignores SIGINT (the parent decides when to stop) and holds the read end of a pipe whose only
writer is the parent: a watchdog thread waits on it and ends the worker at end-of-file, which
the operating system delivers when the parent dies however it dies. (Watching the parent pid
would not do: with forkserver a worker's parent is the fork server, which outlives the main
process as long as any worker does.) So neither a Ctrl-C nor a `kill -9` leaves workers running.
When the parent stops early (an interrupt or a failed worker) it terminates every worker before
it re-raises. A worker that fails reports its error, which the parent raises as `WorkerCrashed`.
"""

from __future__ import annotations

import contextlib
import os
import queue
import signal
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from marskit.errors import MarskitError

STOP_SECONDS = 3.0  # how long a terminated worker gets before it is killed


class WorkerCrashed(MarskitError):
    """A worker process raised or died; the message carries its error."""


Report = Callable[[int, tuple[Any, ...]], None]


def _die_with_parent(lifeline: Any) -> None:
    """Exit as soon as the parent's end of `lifeline` is closed (the parent ended)."""

    def watch() -> None:
        with contextlib.suppress(EOFError, OSError):
            while True:
                lifeline.recv()
        os._exit(1)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _entry(
    target: Callable[..., Any], index: int, args: tuple[Any, ...], messages: Any, lifeline: Any
) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(lifeline)

    def report(*values: Any) -> None:
        messages.put(("report", index, values))

    try:
        result = target(*args, report)
    except BaseException as exc:
        last = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" at {last[0].filename}:{last[0].lineno}" if last else ""
        messages.put(("error", index, f"{type(exc).__name__}: {exc}{where}"))
    else:
        messages.put(("done", index, result))


def run_workers(
    context: Any, target: Callable[..., Any], tasks: Sequence[tuple[Any, ...]], on_report: Report
) -> list[Any]:
    """`target(*task, report)` in one process per task; `report(*values)` reaches `on_report(i, values)`."""
    messages = context.Queue()
    lifeline, held = context.Pipe(duplex=False)  # workers read; only this process holds the writer
    processes = [
        context.Process(target=_entry, args=(target, i, task, messages, lifeline), daemon=True)
        for i, task in enumerate(tasks)
    ]
    try:
        for process in processes:
            process.start()
        lifeline.close()
        return _gather(processes, messages, on_report)
    finally:
        _stop(processes)
        held.close()


def _gather(processes: list[Any], messages: Any, on_report: Report) -> list[Any]:
    results: dict[int, Any] = {}
    while len(results) < len(processes):
        try:
            kind, index, payload = messages.get(timeout=0.1)
        except queue.Empty:
            for index, process in enumerate(processes):
                if index not in results and process.exitcode is not None and messages.empty():
                    raise WorkerCrashed(
                        f"worker {index} died (exit code {process.exitcode}) before it reported a result"
                    ) from None
            continue
        if kind == "report":
            on_report(index, payload)
        elif kind == "error":
            raise WorkerCrashed(f"worker {index} crashed: {payload}")
        else:
            results[index] = payload
    return [results[i] for i in range(len(processes))]


def _stop(processes: list[Any]) -> None:
    """Terminate what still runs, then kill what ignores it."""
    for process in processes:
        if process.is_alive():
            process.terminate()
    deadline = time.monotonic() + STOP_SECONDS
    for process in processes:
        if process.pid is None:
            continue
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.kill()
            process.join(1.0)
