"""The Ray backend: each task is a Ray core task (one CPU by default, a GPU fraction when asked).

No shared filesystem is assumed. A task's inputs (a representation, a dataset) are packed once from
the driver's store and put in Ray's object store; on the node the task unpacks them into its own
scratch store, and its outputs come back as a packed, hash-verified archive that the driver
unpacks into its store.
"""

from __future__ import annotations

import logging
import re
import socket
from typing import Any

from marskit.errors import ConfigError, MarskitError
from marskit.sweep.plan import Task
from marskit.sweep.worker import execute_in_scratch

CONNECT_TIMEOUT_SECONDS = 5.0


class RayBackend:
    """Tasks on the Ray cluster at `address` ("auto", "HOST:PORT", "ray://..."), or on a local instance."""

    def __init__(
        self,
        address: str | None = None,
        *,
        workers: int | None = None,
        cpus_per_trial: float = 1.0,
        gpus_per_trial: float = 0.0,
        scratch: str | None = None,
    ) -> None:
        self.address, self.workers = address, workers
        self.cpus_per_trial, self.gpus_per_trial, self.scratch = cpus_per_trial, gpus_per_trial, scratch
        self.slots = workers or 1
        self._ray: Any = None
        self._remote: Any = None
        self._started_here = False
        self._inputs: dict[tuple[tuple[str, str], ...], Any] = {}

    def start(self) -> None:
        """Connect (or start a local instance); a missing extra or an unreachable address fails here."""
        try:
            import ray
        except ImportError:
            raise ConfigError("--backend ray needs Ray: pip install 'marskit[ray]'") from None
        self._ray = ray
        if not ray.is_initialized():
            _check_reachable(self.address)
            try:
                ray.init(
                    address=self.address,
                    num_cpus=self.workers if self.address is None else None,
                    include_dashboard=False,
                    log_to_driver=False,
                    logging_level=logging.WARNING,
                )
            except Exception as exc:
                raise MarskitError(
                    f"cannot reach the Ray cluster at {self.address}: {_one_line(exc)}"
                ) from None
            self._started_here = True
        options = {"num_cpus": self.cpus_per_trial, "num_gpus": self.gpus_per_trial, "max_retries": 0}
        self._remote = ray.remote(**options)(execute_in_scratch)
        capacity = int(ray.cluster_resources().get("CPU", 1) // max(self.cpus_per_trial, 1e-9))
        self.slots = max(1, min(capacity, self.workers or capacity))

    def submit(self, task: Task, device: str) -> Any:
        return self._remote.remote(task, device, self._packed(task.inputs), self.scratch)

    def wait(self, handles: list[Any], timeout: float) -> list[tuple[Any, dict[str, Any]]]:
        from marskit.archive import unpack

        ray = self._ray
        ready, rest = ray.wait(handles, num_returns=1, timeout=timeout)
        if ready and rest:
            more, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
            ready += more
        finished = []
        for ref in ready:
            try:
                outcome, packed = ray.get(ref)
                if packed:
                    unpack(packed)  # the outputs come home, verified, into the driver's store
            except Exception as exc:
                outcome = {"status": "failed", "error": _one_line(exc)}
            finished.append((ref, outcome))
        return finished

    def interrupt(self, handles: list[Any]) -> None:
        """Raise KeyboardInterrupt in the running tasks; their checkpoints stay in the node's scratch."""
        for ref in handles:
            self._ray.cancel(ref)

    def close(self) -> None:
        if self._started_here and self._ray is not None:
            self._ray.shutdown()
            self._started_here = False

    def _packed(self, inputs: tuple[tuple[str, str], ...]) -> Any:
        """The archive of a task's inputs, packed once and shared through Ray's object store."""
        if not inputs:
            return None
        if inputs not in self._inputs:
            from marskit.archive import pack_bytes
            from marskit.data import ids

            refs = [ref for kind, ref in inputs if kind == "artifact"]
            # a dataset only Algorithm 1's updates read may be missing: the trial then warns
            datasets = [ref for kind, ref in inputs if kind == "dataset" and ids.exists(ref)]
            data, _ = pack_bytes(refs, datasets=datasets)
            self._inputs[inputs] = self._ray.put(data)
        return self._inputs[inputs]


def _check_reachable(address: str | None) -> None:
    """HOST:PORT answers within seconds, or a one-line error (Ray itself would wait much longer)."""
    match = re.fullmatch(r"(?:ray://)?([^:/]+):(\d+)", address or "")
    if match is None:
        return
    try:
        socket.create_connection((match[1], int(match[2])), timeout=CONNECT_TIMEOUT_SECONDS).close()
    except OSError as exc:
        raise MarskitError(f"cannot reach the Ray cluster at {address}: {exc.strerror or exc}") from None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:300]}"
