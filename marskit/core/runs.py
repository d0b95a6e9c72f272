"""Run folders: `MARSKIT_HOME/runs/RUN_ID/` with the config used, CSV and tensorboard logs, checkpoints."""

from __future__ import annotations

import csv
import functools
import json
import logging
import secrets
import threading
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from marskit.core.atomic import recover_dir, write_text_atomic
from marskit.core.extras import install_hint
from marskit.core.home import ensure_writable, runs_root
from marskit.core.provenance import run_provenance
from marskit.errors import RunError

log = logging.getLogger(__name__)

CONFIG = "config.json"
CHECKPOINT = "checkpoint"
RESULT = "result.json"

ProgressCallback = Callable[[int, int, dict[str, float]], None]
"""Called as `progress(done, total, latest_metrics)`; the CLI draws a progress bar from it."""

_opened: list[Run] = []  # runs this process created or reopened, newest last


def last_opened_run() -> Run | None:
    """The run this process most recently created or reopened: after an interrupt, the one to resume."""
    return _opened[-1] if _opened else None


def forget_opened_runs() -> None:
    """Start a new command with no run on record (several commands may share one process in tests)."""
    _opened.clear()


class Run:
    """One training run's folder. Logs go to `GROUP.csv` and tensorboard under the tag `GROUP/key`."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._writer: Any = None

    @property
    def id(self) -> str:
        return self.path.name

    @classmethod
    def create(cls, stage: str, name: str, config: dict[str, Any], **recorded: Any) -> Run:
        """A new run folder; `recorded` (e.g. the input refs) is stored beside the config."""
        root = ensure_writable(runs_root())
        stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
        path = root / f"{stage}-{name}-{stamp}-{secrets.token_hex(2)}"
        path.mkdir()
        (path / CONFIG).write_text(
            json.dumps(
                {"stage": stage, "name": name, "config": config, "code": run_provenance(), **recorded},
                indent=2,
            )
        )
        _opened.append(cls(path))
        return _opened[-1]

    @classmethod
    def open(cls, run: str | Path, stage: str) -> Run:
        """An existing run to resume, by id (a folder name under runs/) or path."""
        path = Path(run) if Path(run).is_dir() else runs_root() / str(run)
        if not (path / CONFIG).is_file():
            known = sorted(p.name for p in runs_root().glob(f"{stage}-*")) if runs_root().is_dir() else []
            hint = f" (runs of this stage: {', '.join(known[-5:])})" if known else ""
            raise RunError(f"no run {run!r} to resume{hint}")
        recorded = json.loads((path / CONFIG).read_text())
        if recorded.get("stage") != stage:
            raise RunError(f"run {run!r} is a {recorded.get('stage')} run, not a {stage} run")
        if (path / RESULT).is_file():
            artifact = json.loads((path / RESULT).read_text()).get("artifact")
            raise RunError(f"run {path.name} has finished; it made {artifact}: nothing to resume")
        recover_dir(path / CHECKPOINT)  # a kill between the two renames of a checkpoint swap
        if not (path / CHECKPOINT).is_dir():
            raise RunError(f"run {path.name} stopped before its first checkpoint: nothing can be resumed")
        _opened.append(cls(path))
        return _opened[-1]

    def recorded(self) -> dict[str, Any]:
        return json.loads((self.path / CONFIG).read_text())

    def finish(self, artifact_ref: str) -> None:
        """Mark the run finished: it made `artifact_ref`, and resuming it is refused from now on."""
        write_text_atomic(self.path / RESULT, json.dumps({"artifact": artifact_ref}))

    @property
    def checkpoint(self) -> Path:
        return self.path / CHECKPOINT

    def log(self, group: str, step: int, metrics: dict[str, float]) -> None:
        file = self.path / f"{group}.csv"
        new = not file.exists()
        with open(file, "a", newline="") as handle:
            writer = csv.writer(handle)
            if new:
                writer.writerow(["step", *metrics])
            writer.writerow([step, *(f"{v:.6g}" for v in metrics.values())])
        tensorboard = self._tensorboard()
        if tensorboard is not None:
            for key, value in metrics.items():
                tensorboard.add_scalar(f"{group}/{key}", value, step)

    def hparams(self, params: dict[str, Any], metrics: dict[str, float]) -> None:
        """The run's settings (nested tables flattened as `table.key`) beside its final metrics,
        for tensorboard's hyperparameter view."""
        tensorboard = self._tensorboard()
        if tensorboard is not None:
            tensorboard.add_hparams(_flat(params), metrics, run_name=".")

    def read_log(self, group: str) -> list[dict[str, float]]:
        file = self.path / f"{group}.csv"
        if not file.exists():
            return []
        with open(file, newline="") as handle:
            return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(handle)]

    def truncate_logs(self, step: int) -> None:
        """Drop CSV rows written after `step` (the last checkpoint) so a resumed run logs them once."""
        for file in self.path.glob("*.csv"):
            lines = file.read_text().splitlines(keepends=True)
            kept = lines[:1] + [line for line in lines[1:] if int(line.split(",", 1)[0]) <= step]
            file.write_text("".join(kept))

    def close(self, timeout: float = 10.0) -> None:
        """Flush and close the tensorboard writer, waiting at most `timeout` seconds.

        An interrupt that lands inside tensorboard's writer can leave its thread waiting forever;
        the run's CSV logs and checkpoint do not depend on it, so a stuck close is given up.
        """
        if self._writer is not None:
            writer, self._writer = self._writer, None
            closer = threading.Thread(target=writer.close, name="tensorboard-close", daemon=True)
            closer.start()
            closer.join(timeout)

    def _tensorboard(self) -> Any:
        """The run's SummaryWriter, or None without the tensorboard extra (the CSV files stay)."""
        if self._writer is None:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError:
                _warn_no_tensorboard()
                return None
            self._writer = SummaryWriter(log_dir=str(self.path / "tensorboard"))
        return self._writer


def _flat(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in values.items():
        if isinstance(value, dict):
            flat |= _flat(value, f"{prefix}{key}.")
        else:
            scalar = isinstance(value, int | float | str | bool) or value is None
            flat[prefix + key] = value if scalar else str(value)
    return flat


def recorded_config(resume: str | Path | None, stage: str) -> dict[str, Any] | None:
    """The config values run `resume` of `stage` was started with (None for a new run)."""
    return None if resume is None else Run.open(resume, stage).recorded()["config"]


@functools.cache
def _warn_no_tensorboard() -> None:
    log.warning("tensorboard is not installed: runs log CSV files only (%s)", install_hint("tensorboard"))
