"""Learning-quality runs for docs/benchmarks.md: one variant (a set of overrides) over seeds.

    python benchmarks/learning.py --env Hopper-v5 --schedule constant:8 --steps 300000 \
        --seeds 0 1 2 3 4 --methods mars frameskip --workers 2 --out benchmarks/results/hopper-c8.jsonl

Each output line is one run (method, seed, overrides, final and best evaluation return, the curve,
the wall time). `--set key=value` overrides a FinetuneConfig field and `--rep-set key=value` a
RepresentationConfig field for every run: one change at a time, that is the variant. The runs go
through `marskit.sweep` (its records and tables in MARSKIT_HOME/sweeps/STEM-OF-OUT), so an
interrupted variant continues where it stopped when started again.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import torch

from marskit.core.home import marskit_home
from marskit.sweep import LocalBackend, PretrainSpec, SweepProgress, SweepSpec, run_sweep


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
    parser.add_argument("--dataset-policy", default="random", help="policy of the pretraining data")
    parser.add_argument("--set", action="append", default=[], help="FinetuneConfig key=value")
    parser.add_argument("--rep-set", action="append", default=[], help="RepresentationConfig key=value")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    rep_overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.rep_set)}
    spec = SweepSpec(
        name="learning",
        envs=(args.env,),
        seeds=tuple(args.seeds),
        schedules=(args.schedule,),
        methods=tuple(args.methods),
        steps=(args.steps,),
        pretrain=PretrainSpec(
            dataset_policy=args.dataset_policy, settings={"steps": args.pretrain_steps, **rep_overrides}
        ),
        finetune_variants=(overrides,),
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)

    def append(progress: SweepProgress) -> None:
        record = progress.record
        if record is None or record.get("status") != "ok":
            return
        record = {**record, "rep_overrides": rep_overrides}
        if record["method"] == "mars" and args.dataset_policy != "random":
            record["rep_overrides"] = {**rep_overrides, "data": args.dataset_policy}
        with open(args.out, "a") as handle:
            handle.write(json.dumps(record) + "\n")
        print(
            f"{record['method']} seed {record['seed']}: final {record['final_return']:.0f} "
            f"best {record['best_return']:.0f} ({record['wall_seconds']:.0f} s)",
            flush=True,
        )

    sweep_out = marskit_home() / "sweeps" / args.out.stem
    run_sweep(
        spec, sweep_out, LocalBackend(args.workers), device="cpu", on_progress=append, source="learning"
    )


if __name__ == "__main__":
    torch.set_num_threads(1)  # small MLPs: one thread per run, runs side by side
    os.environ.setdefault("MARSKIT_HOME", str(Path.home() / ".marskit-bench"))
    main()
