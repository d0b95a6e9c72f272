"""Sweep scaling for docs/benchmarks/sweeps.md: 8 tiny trials on 2 workers, local processes and Ray.

    python benchmarks/bench_sweep.py --trials 8 --workers 2 --steps 2000

Each backend runs the same spec in fresh temporary stores. The speedup is the sum of the trials' own
times (measured inside each worker) over the sweep's wall time; the overhead per trial is the slot
time not spent in a trial, workers x wall - sum, divided by the number of trials.
"""

from __future__ import annotations

import argparse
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
        started = time.perf_counter()
        result = run_sweep(spec_from_dict(values), Path(folder) / "out", backend, device="cpu")
        wall = time.perf_counter() - started
    own = [r["wall_seconds"] for r in result.records]
    overhead = (workers * wall - sum(own)) / len(own)
    return (
        f"| {name} | {len(own)} | {wall:.1f} | {sum(own):.1f} | {min(own):.1f}-{max(own):.1f} | "
        f"{sum(own) / wall:.2f}x | {overhead:.2f} |"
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
    print("| backend | trials | wall s | sum of trial s | per trial s | speedup | overhead per trial s |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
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
