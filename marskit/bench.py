"""Comparisons of methods over seeds: several finetune runs side by side, a table and a plot.

Each run is one process (spawned, one torch thread); `workers` of them run at once.
"""

from __future__ import annotations

import multiprocessing as mp
import re
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from marskit.artifacts import ArtifactStore
from marskit.core.config import load_config
from marskit.envs import parse_schedule
from marskit.plots import plot_runs

DATASET_STEPS = 100_000


@dataclass(frozen=True)
class Job:
    env_id: str
    method: str
    seed: int
    schedule: str
    steps: int
    representation: str | None
    overrides: dict[str, Any] = field(default_factory=dict)


def _env_name(env_id: str) -> str:
    return env_id.split("-")[0].lower()


def _data_source(policy: str) -> str:
    """The collection policy as a name part: a policy ref names the data too."""
    return policy.replace(":", "-").replace("/", "-")


def representation_name(env_id: str, interval: int, policy: str, overrides: dict[str, Any]) -> str:
    """hopper-c8[-DATA][-KEYVALUE...]: one artifact per pretraining variant, in [A-Za-z0-9._-]."""
    data = "" if policy == "random" else f"-{_data_source(policy)}"
    # a list value such as [0, 100] becomes 0_100
    parts = [f"{k}{re.sub(r'[^A-Za-z0-9.]+', '_', str(v)).strip('_')}" for k, v in sorted(overrides.items())]
    return "-".join([f"{_env_name(env_id)}-c{interval}{data}", *parts])


def prepare_representation(
    env_id: str,
    interval: int,
    pretrain_steps: int = 20_000,
    overrides: dict[str, Any] | None = None,
    policy: str = "random",
) -> str:
    """Collect a 100k-step dataset with `policy` and pretrain on it, once; return the representation ref."""
    from marskit.data.collect import collect
    from marskit.data.store import list_datasets
    from marskit.representation import RepresentationConfig, pretrain

    overrides = overrides or {}
    dataset = f"{_env_name(env_id)}/{_data_source(policy)}-100k-v0"
    if dataset not in list_datasets():
        collect(env_id, policy, steps=DATASET_STEPS, episodes=None, seed=0, dataset_id=dataset)
    rep_name = representation_name(env_id, interval, policy, overrides)
    if ArtifactStore().versions(rep_name):
        return rep_name
    values = {"interval": interval, "steps": pretrain_steps, **overrides}
    pretrain(dataset, load_config(RepresentationConfig, None, values), name=rep_name, device="cpu")
    return rep_name


def run_job(job: Job) -> dict[str, Any]:
    """One finetune run; what a comparison records of it."""
    import torch

    torch.set_num_threads(1)
    from marskit.finetune import FinetuneConfig, finetune

    values = {
        "env_id": job.env_id,
        "method": job.method,
        "schedule": job.schedule,
        "steps": job.steps,
        "seed": job.seed,
        **job.overrides,
    }
    if job.method == "ideal":
        values.pop("schedule")
    config = load_config(FinetuneConfig, None, values)
    started = time.perf_counter()
    rep = job.representation if job.method == "mars" else None
    result = finetune(rep, config, name=f"bench-{job.method}-s{job.seed}", device="cpu")
    curve = result.run.read_log("eval")
    return {
        "method": job.method,
        "algo": config.algo,
        "seed": job.seed,
        "overrides": job.overrides,
        "representation": rep,
        "final_return": result.evaluation.mean_return,
        "best_return": max(row["return_mean"] for row in curve),
        "curve": [(int(row["step"]), row["return_mean"]) for row in curve],
        "env_steps_per_second": result.env_steps_per_second,
        "wall_seconds": time.perf_counter() - started,
        "run": result.run.id,
        "policy": result.artifact.ref,
    }


def run_jobs(jobs: list[Job], workers: int) -> Iterator[dict[str, Any]]:
    """Run the jobs `workers` at a time, yielding each record as its run finishes."""
    with mp.get_context("spawn").Pool(workers, maxtasksperchild=1) as pool:
        yield from pool.imap_unordered(run_job, jobs)


def summary_table(records: list[dict[str, Any]], label: Callable[[dict[str, Any]], str] | None = None) -> str:
    """Markdown: final evaluation return mean, std and median over seeds, per method (or `label`)."""
    label_of = label or method_label
    lines = [
        "| method | seeds | final return mean ± std | median | best (mean over seeds) |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for name in sorted({label_of(r) for r in records}):
        group = [r for r in records if label_of(r) == name]
        final = np.array([r["final_return"] for r in group])
        best = np.mean([r["best_return"] for r in group])
        lines.append(
            f"| {name} | {len(group)} | {final.mean():.0f} ± {final.std():.0f} | "
            f"{np.median(final):.0f} | {best:.0f} |"
        )
    return "\n".join(lines)


def compare(
    env_id: str,
    schedule: str,
    methods: list[str],
    seeds: list[int],
    steps: int,
    *,
    representation: str | None,
    workers: int,
    out: Path,
    on_record: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[str, Path]:
    """`marskit bench`: every method x seed, then `out/results.md` and `out/curves.png`."""
    interval = parse_schedule(schedule).c_max  # a malformed schedule fails here, before any run
    if "mars" in methods and representation is None:
        representation = prepare_representation(env_id, interval)
    elif "mars" in methods:
        ArtifactStore().load(representation, kind="representation")  # fail before spawning runs
    jobs = [Job(env_id, m, s, schedule, steps, representation) for s in seeds for m in methods]
    records = []
    for record in run_jobs(jobs, workers):
        records.append(record)
        if on_record is not None:
            on_record(record)
    out.mkdir(parents=True, exist_ok=True)
    table = summary_table(records)
    (out / "results.md").write_text(f"{env_id}, {schedule}, {steps} environment steps\n\n{table}\n")
    plot = plot_runs([r["run"] for r in records], out / "curves.png")
    return table, plot


def method_label(record: dict[str, Any]) -> str:
    """MARS-TD3, TD3-frameskip, ...: the names the paper uses."""
    algo = record.get("algo", "td3").upper()
    return f"MARS-{algo}" if record["method"] == "mars" else f"{algo}-{record['method']}"
