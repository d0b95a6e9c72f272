"""Tables and curves for docs/benchmarks.md from the JSON lines of benchmarks/learning.py.

python benchmarks/summarize.py benchmarks/results/hopper-c8-default.jsonl --plot docs/img/hopper-c8.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from marskit.bench import summary_table
from marskit.plots import Curve, plot_curves


def load(files: list[Path]) -> list[dict]:
    return [json.loads(line) for file in files for line in file.read_text().splitlines() if line]


def variant(record: dict) -> str:
    parts = [
        f"{k}={v}"
        for k, v in sorted({**record.get("overrides", {}), **record.get("rep_overrides", {})}.items())
    ]
    return record["method"] + (f" ({', '.join(parts)})" if parts else "")


def curves(records: list[dict]) -> list[Curve]:
    found = []
    for label in sorted({variant(r) for r in records}):
        group = [r for r in records if variant(r) == label]
        end = min(r["curve"][-1][0] for r in group)
        grid = np.array([s for s, _ in group[0]["curve"] if s <= end], dtype=float)
        values = np.stack([np.interp(grid, *zip(*r["curve"], strict=True)) for r in group])
        found.append(Curve(label, grid, values.mean(0), values.std(0), len(group)))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", type=Path, nargs="+")
    parser.add_argument("--plot", type=Path)
    parser.add_argument("--title", default="Hopper-v5 · constant:8")
    args = parser.parse_args()
    records = load(args.files)
    print(summary_table(records, label=variant))
    for record in sorted(records, key=lambda r: (variant(r), r["seed"])):
        print(
            f"- {variant(record)} seed {record['seed']}: final {record['final_return']:.0f}, "
            f"best {record['best_return']:.0f}, {record['env_steps_per_second']:.0f} env steps/s"
        )
    if args.plot:
        plot_curves(curves(records), args.title, args.plot)


if __name__ == "__main__":
    main()
