"""Running a sweep: one code path for the DAG, the records and the skipping; a backend only runs tasks.

A rerun with the same spec and `out` skips what is finished (datasets and representations in the
store, trials with an "ok" line in results.jsonl and their policy in the store), resumes an
interrupted task from its checkpoint, and retries a failed one.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from marskit.errors import ConfigError, MarskitError
from marskit.sweep.plan import Plan, Task, plan_sweep
from marskit.sweep.report import CURVES, RESULTS, read_records, write_records, write_report
from marskit.sweep.spec import SweepSpec

log = logging.getLogger(__name__)
ATTEMPTS = 2  # a failed task is retried once, from the start
PLOT_EVERY_SECONDS = 30.0  # curves.png is redrawn at most this often while trials run (and at the end)


class Backend(Protocol):
    """Runs tasks somewhere: `submit` returns a handle, `wait` the outcomes of finished handles."""

    slots: int

    def start(self) -> None: ...
    def submit(self, task: Task, device: str) -> Any: ...
    def wait(self, handles: list[Any], timeout: float) -> list[tuple[Any, dict[str, Any]]]: ...
    def interrupt(self, handles: list[Any]) -> None: ...
    def close(self) -> None: ...


class SweepInterrupted(MarskitError):
    """Ctrl-C: running tasks stopped at their last checkpoint; the same command continues."""


@dataclass
class SweepProgress:
    """What a display shows: trial counts, and the event that changed them."""

    total: int
    skipped: int = 0
    finished: int = 0
    failed: int = 0
    running: int = 0
    event: str = ""
    record: dict[str, Any] | None = None
    tasks_running: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class SweepResult:
    records: list[dict[str, Any]]  # every trial of the spec that has a record, finished or failed
    results: Path
    tables: Path
    curves: Path | None
    progress: SweepProgress


def run_sweep(
    spec: SweepSpec,
    out: Path,
    backend: Backend | None = None,
    *,
    device: str = "cpu",
    on_progress: Callable[[SweepProgress], None] | None = None,
    source: str = "sweep spec",
) -> SweepResult:
    """Plan (every check first), skip what is done, then run the rest on `backend` (default: local, 2)."""
    from marskit.sweep.local import LocalBackend

    plan = plan_sweep(spec, source)
    out = Path(out)
    records = read_records(out)
    pending, recovered = _pending(plan, records)
    records.update(recovered)
    backend = backend or LocalBackend(2)
    backend.start()
    trials = {t.name for t in plan.trials}
    progress = SweepProgress(
        total=len(plan.trials), skipped=len(trials) - sum(t.kind == "finetune" for t in pending)
    )
    out.mkdir(parents=True, exist_ok=True)
    scheduler = _Scheduler(
        plan, pending, records, backend, device, out, progress, on_progress or (lambda p: None)
    )
    try:
        scheduler.run()
    except KeyboardInterrupt as exc:
        scheduler.flush()
        backend.interrupt(list(scheduler.running))
        raise SweepInterrupted(scheduler.interrupted_message()) from exc  # the cause names the signal
    finally:
        backend.close()
    if scheduler.interrupted:
        raise SweepInterrupted(scheduler.interrupted_message())
    mine = [records[name] for name in records if name in trials]
    tables, curves = write_report(out, mine, plot=scheduler.undrawn or not (out / CURVES).is_file())
    curves = out / CURVES if (out / CURVES).is_file() else None
    if recovered or not (out / RESULTS).is_file():
        write_records(out, list(records.values()))
    return SweepResult(mine, out / "results.jsonl", tables, curves, progress)


def _pending(plan: Plan, records: dict[str, dict[str, Any]]) -> tuple[list[Task], dict[str, dict[str, Any]]]:
    """The tasks still to run, and records rebuilt for trials whose policy is stored but not recorded."""
    from marskit.artifacts import ArtifactStore
    from marskit.data import ids

    store = ArtifactStore()
    reps_done = {t.name for t in plan.representations if _representation_done(store, t)}
    wanted = {n for t in plan.representations if t.name not in reps_done for n in t.needs}
    pending = [t for t in plan.datasets if t.name in wanted and not ids.exists(t.name)]
    pending += [t for t in plan.representations if t.name not in reps_done]
    recovered = {}
    for trial in plan.trials:
        if not store.versions(trial.name):
            pending.append(trial)
        elif records.get(trial.name, {}).get("status") != "ok":
            recovered[trial.name] = _recover(store, trial)
    return pending, recovered


def _representation_done(store: Any, task: Task) -> bool:
    """In the store already; with other settings than the spec's it is an error, not a silent reuse."""
    if not store.versions(task.name):
        return False
    made = store.load(task.name, kind="representation").manifest
    config = made["config"]
    for key in task.params["checked"]:
        if config.get(key) != task.params["config"][key]:
            raise ConfigError(
                f"representation {task.name} is in the store with {key}={config.get(key)!r}, not "
                f"{task.params['config'][key]!r}; remove it (or its store) to make it again"
            )
    return True


def _recover(store: Any, trial: Task) -> dict[str, Any]:
    """A finished trial whose line was lost (Ctrl-C between the save and the write): from its manifest."""
    from marskit.core.home import runs_root
    from marskit.core.runs import Run

    artifact = store.load(trial.name, kind="policy")
    metrics = artifact.manifest["metrics"]
    run = runs_root() / str(metrics.get("run"))
    rows = Run(run).read_log("eval") if run.is_dir() else []
    curve = [(int(row["step"]), row["return_mean"]) for row in rows]
    final = metrics["eval/return_mean"]
    return {
        **trial.params["record"],
        "trial": trial.name,
        "policy": artifact.ref,
        "run": metrics.get("run"),
        "final_return": final,
        "best_return": max([final, *(v for _, v in curve)]),
        "curve": curve,
        "status": "ok",
        "wall_seconds": None,
        "error": None,
    }


class _Scheduler:
    """Submits each task when its inputs are done, records trials as they finish, retries failures once."""

    def __init__(
        self,
        plan: Plan,
        pending: list[Task],
        records: dict[str, dict[str, Any]],
        backend: Backend,
        device: str,
        out: Path,
        progress: SweepProgress,
        notify: Callable[[SweepProgress], None],
    ) -> None:
        self.plan, self.pending, self.records = plan, pending, records
        self.backend, self.device, self.out = backend, device, out
        self.progress, self.notify = progress, notify
        self.running: dict[Any, Task] = {}
        self.waiting = {t.name for t in pending}
        self.failed: dict[str, str] = {}
        self.attempts: dict[str, int] = {}
        self.interrupted: list[str] = []
        self.plotted = 0.0
        self.undrawn = False  # a record arrived after curves.png was last drawn
        self.unwritten = False  # a record is not in results.jsonl yet

    def run(self) -> None:
        self._changed("start")
        while self.pending or self.running:
            self._submit_ready()
            for handle, outcome in self.backend.wait(list(self.running), timeout=0.5):
                self._finished(self.running.pop(handle), outcome)
            self._submit_ready()  # the freed slots first, then the files
            self.flush()

    def _submit_ready(self) -> None:
        for task in list(self.pending):
            broken = [n for n in task.needs if n in self.failed]
            if broken:
                self.pending.remove(task)
                self._fail(task, {"error": f"its input {broken[0]} failed: {self.failed[broken[0]]}"})
            elif not any(n in self.waiting for n in task.needs) and len(self.running) < self.backend.slots:
                self.pending.remove(task)
                self.attempts[task.name] = self.attempts.get(task.name, 0) + 1
                self.running[self.backend.submit(task, self.device)] = task
                self._changed(f"started {task.kind} {task.name}")

    def _finished(self, task: Task, outcome: dict[str, Any]) -> None:
        status = outcome.get("status")
        if status == "ok":
            self.waiting.discard(task.name)
            if task.kind == "finetune":
                record = {**outcome["record"], "status": "ok", "error": None}
                record.update({k: outcome.get(k) for k in ("wall_seconds", "worker", "started_at")})
                self._record(record, finished=True)
            self._changed(f"{task.kind} {task.name} done", self.records.get(task.name))
        elif status == "interrupted":
            self.interrupted.append(task.name)
            self._changed(f"{task.kind} {task.name} interrupted")
        elif self.attempts.get(task.name, 0) < ATTEMPTS:
            log.warning(
                "%s %s failed (%s); retrying from the start", task.kind, task.name, outcome.get("error")
            )
            self.pending.insert(
                0, Task(task.kind, task.name, task.params, task.needs, task.inputs, fresh=True)
            )
            self._changed(f"{task.kind} {task.name} failed; retrying: {outcome.get('error')}")
        else:
            self._fail(task, outcome)

    def _fail(self, task: Task, outcome: dict[str, Any]) -> None:
        self.waiting.discard(task.name)
        self.failed[task.name] = str(outcome.get("error"))
        if task.kind == "finetune":
            record = {
                **task.params["record"],
                "trial": task.name,
                "status": "failed",
                "error": outcome.get("error"),
                "wall_seconds": outcome.get("wall_seconds"),
                "policy": None,
                "final_return": None,
                "best_return": None,
            }
            self._record(record, finished=False)
        self._changed(f"{task.kind} {task.name} failed: {outcome.get('error')}", self.records.get(task.name))

    def _record(self, record: dict[str, Any], finished: bool) -> None:
        self.records[record["trial"]] = record
        self.unwritten = True
        if finished:
            self.progress.finished += 1
        else:
            self.progress.failed += 1

    def flush(self) -> None:
        """results.jsonl and results.md after every record; curves.png at most every 30 s."""
        if not self.unwritten:
            return
        write_records(self.out, list(self.records.values()))
        trials = {t.name for t in self.plan.trials}
        plot = time.monotonic() - self.plotted >= PLOT_EVERY_SECONDS  # the driver shares the cores
        write_report(self.out, [r for n, r in self.records.items() if n in trials], plot=plot)
        self.plotted = time.monotonic() if plot else self.plotted
        self.undrawn, self.unwritten = not plot, False

    def _changed(self, event: str, record: dict[str, Any] | None = None) -> None:
        self.progress.event, self.progress.record = event, record
        self.progress.tasks_running = [t.name for t in self.running.values()]
        self.progress.running = sum(t.kind == "finetune" for t in self.running.values())
        self.notify(self.progress)

    def interrupted_message(self) -> str:
        stopped = sorted({*self.interrupted, *(t.name for t in self.running.values())})
        return (
            f"interrupted: {self.progress.finished + self.progress.skipped} of {self.progress.total} trials "
            f"finished, {len(stopped)} stopped at their last checkpoint; run the same command again to "
            f"continue (finished trials are skipped, stopped ones resume)"
        )
