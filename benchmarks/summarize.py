"""Tables and curves for docs/benchmarks.md from the JSON lines of benchmarks/learning.py.

python benchmarks/summarize.py benchmarks/results/hopper-c8-default.jsonl --plot docs/img/hopper-c8.png

A file may name the methods to take from it: `FILE:frameskip,advance`. `--at STEPS` reads longer
runs at their evaluation at STEPS (ideal TD3 does not see the schedule, so one 300k ideal run serves
every table of its environment up to 300k).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from marskit.bench import method_label, summary_table
from marskit.finetune import FinetuneConfig
from marskit.plots import plot_curves, record_curves
from marskit.representation import RepresentationConfig


def load(sources: list[str]) -> list[dict]:
    """Every record of every `FILE` or `FILE:METHOD,METHOD` source."""
    records = []
    for source in sources:
        path, _, methods = source.partition(":")
        wanted = set(methods.split(",")) if methods else None
        found = [json.loads(line) for line in Path(path).read_text().splitlines() if line]
        records += [r for r in found if wanted is None or r["method"] in wanted]
    return records


def variant(record: dict) -> str:
    """The method's name and what the run changed from today's defaults."""
    defaults = {**asdict(FinetuneConfig()), **asdict(RepresentationConfig())}
    changes = {**record.get("overrides", {}), **record.get("rep_overrides", {})}
    parts = [f"{k}={v}" for k, v in sorted(changes.items()) if k != "algo" and defaults.get(k) != v]
    return method_label(record) + (f" ({', '.join(parts)})" if parts else "")


def read_at(record: dict, steps: int) -> dict:
    """The record as if the run had stopped at its first evaluation at or after `steps`.

    (A run evaluates at the first decision boundary past each multiple of `eval_every`.)
    """
    ends = [i for i, (step, _) in enumerate(record["curve"]) if step >= steps]
    if not ends or ends[0] == len(record["curve"]) - 1:
        return record
    curve = record["curve"][: ends[0] + 1]
    best = max(value for _, value in curve)
    return {**record, "curve": curve, "final_return": curve[-1][1], "best_return": best}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("sources", nargs="+", help="FILE or FILE:METHOD,METHOD")
    parser.add_argument("--plot", type=Path)
    parser.add_argument("--title", default="Hopper-v5 · constant:8")
    parser.add_argument("--at", type=int, help="read longer runs at their evaluation at this step")
    args = parser.parse_args()
    records = load(args.sources)
    if args.at is not None:
        records = [read_at(r, args.at) for r in records]
    print(summary_table(records, label=variant))
    for record in sorted(records, key=lambda r: (variant(r), r["seed"])):
        print(
            f"- {variant(record)} seed {record['seed']}: final {record['final_return']:.0f}, "
            f"best {record['best_return']:.0f}, {record['env_steps_per_second']:.0f} env steps/s"
        )
    if args.plot:
        plot_curves(record_curves(records, variant), args.title, args.plot)


if __name__ == "__main__":
    main()
