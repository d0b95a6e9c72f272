"""Learning curves: evaluation return against environment steps, mean and std band over seeds."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marskit.artifacts import ArtifactStore
from marskit.core.home import runs_root
from marskit.core.runs import Run
from marskit.errors import ArtifactError, RunError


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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7, 4.2))
    for curve in found:
        axes.plot(
            curve.steps, curve.mean, label=f"{curve.label} ({curve.seeds} seed{'s' * (curve.seeds > 1)})"
        )
        axes.fill_between(curve.steps, curve.mean - curve.std, curve.mean + curve.std, alpha=0.2)
    axes.set_xlabel("environment steps")
    axes.set_ylabel("evaluation return")
    axes.set_title(title)
    axes.grid(alpha=0.3)
    axes.legend()
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=120)
    plt.close(figure)
    return out


def plot_runs(refs: list[str], out: Path) -> Path:
    """`marskit plot`: learning curves of runs or policies, titled with env and schedule."""
    runs = [open_run(ref) for ref in refs]
    configs = [run.recorded()["config"] for run in runs]
    envs = sorted({c["env_id"] for c in configs})
    schedules = sorted({c["schedule"] for c in configs if c.get("method") != "ideal"})
    title = f"{', '.join(envs)} · {', '.join(schedules) or 'every step'}"
    return plot_curves(curves(runs), title, out)
