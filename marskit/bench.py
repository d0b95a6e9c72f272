"""`marskit bench`: a preset of `marskit sweep`, one env and one schedule, methods side by side over seeds.

The representation of the mars runs is pretrained once on 100k random steps (or given); the runs go
through the sweep (local processes, one torch thread each), so a bench resumes like a sweep does.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from marskit.sweep import LocalBackend, PretrainSpec, SweepProgress, SweepSpec, run_sweep
from marskit.sweep.report import method_label, summary_table

__all__ = ["bench_spec", "compare", "method_label", "summary_table"]


def bench_spec(
    env_id: str,
    schedule: str,
    methods: list[str],
    seeds: list[int],
    steps: int,
    *,
    representation: str | None = None,
    name: str = "bench",
) -> SweepSpec:
    """The sweep that `marskit bench` runs: the default dataset (100k random steps) and pretraining."""
    return SweepSpec(
        name=name,
        envs=(env_id,),
        seeds=tuple(seeds),
        schedules=(schedule,),
        methods=tuple(methods),
        steps=(steps,),
        representation=representation,
        pretrain=PretrainSpec(),
    )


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
    on_progress: Callable[[SweepProgress], None] | None = None,
) -> tuple[str, Path | None]:
    """Every method x seed, then `out/results.md` and `out/curves.png`; finished runs are skipped."""
    spec = bench_spec(env_id, schedule, methods, seeds, steps, representation=representation)
    backend = LocalBackend(workers)
    result = run_sweep(spec, out, backend, device="cpu", on_progress=on_progress, source="bench")
    table = summary_table([r for r in result.records if r.get("status") == "ok"])
    return table, result.curves
