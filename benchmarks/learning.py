"""Learning-quality runs: several finetune/baseline runs side by side, results as JSON lines.

    python benchmarks/learning.py --env Hopper-v5 --schedule constant:8 --steps 300000 \
        --seeds 0 1 2 3 4 --methods mars frameskip --workers 2 --out benchmarks/results/hopper-c8.jsonl

Each line of the output holds one run: method, seed, the variant's overrides, the final and best
evaluation returns, the evaluation curve and the wall time. `--set key=value` overrides a
FinetuneConfig field for every run (one change at a time: that is the variant).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from pathlib import Path
from typing import Any

DATASET_STEPS = 100_000


def prepare(env_id: str, interval: int, pretrain_steps: int, overrides: dict[str, Any]) -> str:
    """Collect the random dataset and pretrain the representation once; return its ref."""
    from marskit.config import load_config
    from marskit.data.collect import collect
    from marskit.data.store import list_datasets
    from marskit.representation import RepresentationConfig, pretrain

    name = env_id.split("-")[0].lower()
    dataset = f"{name}/random-100k-v0"
    if dataset not in list_datasets():
        collect(env_id, "random", steps=DATASET_STEPS, episodes=None, seed=0, dataset_id=dataset)
    suffix = "-".join(f"{k}{v}" for k, v in sorted(overrides.items()))
    rep_name = f"{name}-c{interval}" + (f"-{suffix}" if suffix else "")
    from marskit.artifacts import ArtifactStore

    if ArtifactStore().versions(rep_name):
        return rep_name
    config = load_config(
        RepresentationConfig, None, {"interval": interval, "steps": pretrain_steps, **overrides}
    )
    pretrain(dataset, config, name=rep_name, device="cpu")
    return rep_name


def run_one(job: dict[str, Any]) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    from marskit.config import load_config
    from marskit.finetune import FinetuneConfig, finetune

    method, seed = job["method"], job["seed"]
    values = {"env_id": job["env"], "method": method, "schedule": job["schedule"],
              "steps": job["steps"], "seed": seed, **job["overrides"]}
    if method == "ideal":
        values.pop("schedule")
    config = load_config(FinetuneConfig, None, values)
    started = time.perf_counter()
    result = finetune(job["representation"] if method == "mars" else None, config,
                      name=f"bench-{method}-s{seed}", device="cpu")
    curve = result.run.read_log("eval")
    return {
        "method": method, "seed": seed, "overrides": job["overrides"],
        "representation": job["representation"] if method == "mars" else None,
        "final_return": result.evaluation.mean_return,
        "best_return": max(row["return_mean"] for row in curve),
        "curve": [(int(row["step"]), row["return_mean"]) for row in curve],
        "env_steps_per_second": result.env_steps_per_second,
        "wall_seconds": time.perf_counter() - started, "run": result.run.id,
    }


def parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default="Hopper-v5")
    parser.add_argument("--schedule", default="constant:8")
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--methods", nargs="+", default=["mars", "frameskip"])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--pretrain-steps", type=int, default=20_000)
    parser.add_argument("--set", action="append", default=[], help="FinetuneConfig key=value")
    parser.add_argument("--rep-set", action="append", default=[], help="RepresentationConfig key=value")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    rep_overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.rep_set)}
    interval = int(args.schedule.split(":")[-1])
    representation = None
    if "mars" in args.methods:
        representation = prepare(args.env, interval, args.pretrain_steps, rep_overrides)
    jobs = [{"method": m, "seed": s, "env": args.env, "schedule": args.schedule, "steps": args.steps,
             "overrides": overrides, "representation": representation}
            for s in args.seeds for m in args.methods]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with mp.get_context("spawn").Pool(args.workers, maxtasksperchild=1) as pool:
        for record in pool.imap_unordered(run_one, jobs):
            record["rep_overrides"] = rep_overrides
            with open(args.out, "a") as handle:
                handle.write(json.dumps(record) + "\n")
            print(f"{record['method']} seed {record['seed']}: final {record['final_return']:.0f} "
                  f"best {record['best_return']:.0f} ({record['wall_seconds']:.0f} s)", flush=True)


if __name__ == "__main__":
    import torch

    torch.set_num_threads(1)  # small MLPs: one thread per run, runs side by side
    os.environ.setdefault("MARSKIT_HOME", str(Path.home() / ".marskit-bench"))
    main()
