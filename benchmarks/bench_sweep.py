"""Sweep scaling for docs/benchmarks/sweeps.md: 8 tiny trials on 2 workers, local processes and Ray.

    python benchmarks/bench_sweep.py --trials 8 --workers 2 --steps 2000

Each backend runs the same spec in fresh temporary stores. The speedup is the sum of the trials' own
times (measured inside each worker) over the sweep's wall time; the overhead per trial is the slot
time not spent in a trial, workers x wall - sum, divided by the number of trials. It splits into
the start (from the sweep's start to each worker's first trial: process start, imports, `ray.init`),
the gaps between one worker's trials (the cost that grows with the number of trials), and the end
(the last trial's end to the sweep's return: the last report, the workers' shutdown).
"""

from __future__ import annotations

import argparse
import itertools
import os
import tempfile
import time
from pathlib import Path

from marskit.sweep import LocalBackend, run_sweep, spec_from_dict


def spec(trials: int, steps: int) -> dict:
    return {
        "name": "scaling",
        "envs": ["Hopper-v5"],
        "schedules": ["constant:4"],
        "methods": ["frameskip"],
        "seeds": list(range(trials)),
        "steps": steps,
        "finetune": {"learning_starts": 500, "eval_every": 1000, "eval_episodes": 2},
    }


def measure(name: str, backend: object, values: dict, workers: int) -> str:
    with tempfile.TemporaryDirectory(prefix="mk-scaling-") as folder:
        os.environ["MARSKIT_HOME"] = f"{folder}/home"
        os.environ["MINARI_DATASETS_PATH"] = f"{folder}/minari"
        started, clock = time.perf_counter(), time.time()
        result = run_sweep(spec_from_dict(values), Path(folder) / "out", backend, device="cpu")
        wall = time.perf_counter() - started
    records = sorted(result.records, key=lambda r: r["started_at"])
    own = [r["wall_seconds"] for r in records]
    overhead = (workers * wall - sum(own)) / len(own)
    by_worker: dict[str, list[dict]] = {}
    for record in records:
        by_worker.setdefault(record["worker"], []).append(record)
    first = [trials[0]["started_at"] - clock for trials in by_worker.values()]
    gaps = [
        b["started_at"] - (a["started_at"] + a["wall_seconds"])
        for trials in by_worker.values()
        for a, b in itertools.pairwise(trials)
    ]
    end = clock + wall - max(r["started_at"] + r["wall_seconds"] for r in records)
    return (
        f"| {name} | {len(own)} | {wall:.1f} | {sum(own):.1f} | {min(own):.1f}-{max(own):.1f} | "
        f"{sum(own) / wall:.2f}x | {overhead:.2f} | {sum(first) / len(first):.1f} | "
        f"{sum(gaps) / max(len(gaps), 1):.2f} | {end:.1f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--backends", nargs="+", default=["local", "ray"])
    args = parser.parse_args()
    values = spec(args.trials, args.steps)
    print(f"load average before: {os.getloadavg()[0]:.2f} (1 min), {os.getloadavg()[1]:.2f} (5 min)")
    print(
        "| backend | trials | wall s | sum of trial s | per trial s | speedup | overhead per trial s "
        "| start s | gap between trials s | end s |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name in args.backends:
        if name == "local":
            backend = LocalBackend(args.workers)
        else:
            from marskit.sweep.ray_backend import RayBackend

            backend = RayBackend(workers=args.workers)
        print(measure(name, backend, values, args.workers), flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f} (1 min), {os.getloadavg()[1]:.2f} (5 min)")


if __name__ == "__main__":
    main()
