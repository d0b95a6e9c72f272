"""Learning curves: evaluation return against environment steps, mean and std band over seeds."""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from marskit.artifacts import ArtifactStore
from marskit.core.extras import require
from marskit.core.home import runs_root
from marskit.core.runs import Run
from marskit.errors import ArtifactError, ConfigError, RunError


@dataclass(frozen=True)
class Curve:
    """One method's curve: seeds aligned on a common step grid."""

    label: str
    steps: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    seeds: int


def open_run(ref: str) -> Run:
    """A run by id or path, or the run that made a policy artifact."""
    path = Path(ref)
    if (path / "config.json").is_file():
        return Run(path)
    if (runs_root() / ref / "config.json").is_file():
        return Run(runs_root() / ref)
    try:
        artifact = ArtifactStore().load(ref, kind="policy")
    except ArtifactError as exc:
        raise RunError(f"{ref!r} is neither a run nor a policy artifact ({exc})") from None
    run_id = artifact.manifest["metrics"].get("run")
    if not run_id or not (runs_root() / run_id).is_dir():
        raise RunError(f"the run that made {artifact.ref} is not in {runs_root()}")
    return Run(runs_root() / run_id)


def label_of(run: Run) -> str:
    config = run.recorded()["config"]
    method = config.get("method", "?")
    return (
        f"{method.upper()}-{config.get('algo', 'td3').upper()}"
        if method == "mars"
        else (f"{config.get('algo', 'td3').upper()}-{method}")
    )


def align(seeds: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values) per seed onto one grid: the first seed's evaluations, as many as every seed has.

    A run evaluates at the first decision boundary past each multiple of `eval_every`, so the k-th
    evaluations of two seeds are a few steps apart; each seed is interpolated onto the grid.
    """
    count = min(len(steps) for steps, _ in seeds)
    grid = np.asarray(seeds[0][0][:count], dtype=float)
    return grid, np.stack([np.interp(grid, steps, values) for steps, values in seeds])


def record_curves(records: list[dict[str, Any]], label: Callable[[dict[str, Any]], str]) -> list[Curve]:
    """Mean and std over seeds of each label's curve, from records with a `curve` of (step, return)."""
    found = []
    for name in sorted({label(r) for r in records if r.get("curve")}):
        seeds = [np.asarray(r["curve"], dtype=float) for r in records if r.get("curve") and label(r) == name]
        steps, values = align([(s[:, 0], s[:, 1]) for s in seeds])
        found.append(Curve(name, steps, values.mean(axis=0), values.std(axis=0), len(seeds)))
    return found


def curves(runs: list[Run]) -> list[Curve]:
    """Group runs by method label; each seed's evaluations on the shared grid."""
    grouped: dict[str, list[tuple[np.ndarray, np.ndarray]]] = defaultdict(list)
    for run in runs:
        rows = run.read_log("eval")
        if not rows:
            raise RunError(f"run {run.id} has no evaluations yet")
        steps = np.array([row["step"] for row in rows])
        grouped[label_of(run)].append((steps, np.array([row["return_mean"] for row in rows])))
    result = []
    for label, seeds in grouped.items():
        grid, values = align(seeds)
        result.append(Curve(label, grid, values.mean(axis=0), values.std(axis=0), len(seeds)))
    return result


def plot_curves(found: list[Curve], title: str, out: Path) -> Path:
    """One panel of curves, written to `out` (PNG)."""
    return plot_panels({title: found}, out)


def plot_panels(panels: dict[str, list[Curve]], out: Path) -> Path:
    """One panel per title, side by side, each with its curves' mean and std band; `out` is written
    atomically (a reader sees the old picture or the new one)."""
    matplotlib = require("matplotlib", "plotting learning curves")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, grid = plt.subplots(1, len(panels), figsize=(7 * len(panels), 4.2), squeeze=False)
    for axes, (title, found) in zip(grid[0], panels.items(), strict=True):
        for curve in found:
            label = f"{curve.label} ({curve.seeds} seed{'s' * (curve.seeds > 1)})"
            axes.plot(curve.steps, curve.mean, label=label)
            axes.fill_between(curve.steps, curve.mean - curve.std, curve.mean + curve.std, alpha=0.2)
        axes.set_xlabel("environment steps")
        axes.set_ylabel("evaluation return")
        axes.set_title(title)
        axes.grid(alpha=0.3)
        axes.legend()
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.png")
    try:
        figure.savefig(tmp, format="png", dpi=120)
        os.replace(tmp, out)
    finally:
        plt.close(figure)
        tmp.unlink(missing_ok=True)
    return out


def check_out(out: Path) -> Path:
    """Refuse an output path that cannot become a file, before any run is read."""
    out = Path(out)
    if out.is_dir():
        raise ConfigError(f"--out {out} is a folder; give the path of a .png file to write")
    blocked = next((p for p in out.parents if p.exists() and not p.is_dir()), None)
    if blocked is not None:
        raise ConfigError(f"--out {out} cannot be written: {blocked} is a file, not a folder")
    return out


def plot_runs(refs: list[str], out: Path) -> Path:
    """`marskit plot`: learning curves of runs or policies, titled with env and schedule."""
    out = check_out(out)
    runs = [open_run(ref) for ref in refs]
    configs = [run.recorded()["config"] for run in runs]
    envs = sorted({c["env_id"] for c in configs})
    schedules = sorted({c["schedule"] for c in configs if c.get("method") != "ideal"})
    title = f"{', '.join(envs)} · {', '.join(schedules) or 'every step'}"
    return plot_curves(curves(runs), title, out)
