"""The four-task table of docs/benchmarks.md from sweep results: one table per environment, read at
several budgets, with MARS-TD3's median against TD3-frameskip's and the paper's number beside it.

python benchmarks/suite/report.py benchmarks/suite/results/mars/results.jsonl \
    benchmarks/suite/results/baselines/results.jsonl \
    "benchmarks/suite/results/mars-relabel/results.jsonl=MARS-TD3, online updates" \
    benchmarks/results/hopper-c8-default.jsonl@Hopper-v5:frameskip \
    --at 100000 200000 300000 --plot docs/img/suite-c8.png

A source is a results.jsonl of `marskit sweep` or of benchmarks/learning.py, written
`FILE[@ENV][:METHOD,...][=LABEL]`: ENV for files whose records do not name it, the methods to take
from it, and a label for its rows instead of the method's name. A run is read at its first
evaluation at or after each budget; one that stopped earlier is left out of that budget's column.
"""

from __future__ import annotations

import argparse
import json
import re
from operator import itemgetter
from pathlib import Path

import numpy as np

from marskit.plots import plot_panels, record_curves
from marskit.sweep.report import method_label

PAPER = {"Hopper-v5": 3219, "Walker2d-v5": 4961, "HalfCheetah-v5": 6593, "Ant-v5": 4306}  # MARS-TD3, Table 8
ORDER = ("Hopper-v5", "Walker2d-v5", "HalfCheetah-v5", "Ant-v5")


SOURCE = re.compile(r"(?P<path>[^@:=]+)(@(?P<env>[^:=]+))?(:(?P<methods>[^=]+))?(=(?P<label>.+))?")


def load(sources: list[str]) -> list[dict]:
    records = []
    for source in sources:
        parts = SOURCE.fullmatch(source)
        if parts is None:
            raise SystemExit(f"{source!r} is not FILE[@ENV][:METHOD,...][=LABEL]")
        methods = set(parts["methods"].split(",")) if parts["methods"] else None
        path = Path(parts["path"])
        if not path.is_file():
            raise SystemExit(f"{path}: no such results file")
        for line in path.read_text().splitlines():
            record = json.loads(line) if line.strip() else None
            if not record or record.get("status", "ok") != "ok" or not record.get("curve"):
                continue
            if methods is None or record["method"] in methods:
                name = parts["label"] or method_label(record)
                records.append({**record, "env": record.get("env") or parts["env"], "label": name})
    return records


def value_at(record: dict, steps: int) -> float | None:
    later = [value for step, value in record["curve"] if step >= steps]
    return later[0] if later else None


def table(records: list[dict], env: str, budgets: list[int]) -> str:
    mine = [r for r in records if r["env"] == env]
    heads = " | ".join(f"{b // 1000}k median" for b in budgets)
    lines = [
        f"| method | seeds | {heads} | {budgets[-1] // 1000}k mean ± std | median / frameskip's | paper |",
        "| --- | ---: | " + " | ".join("---:" for _ in budgets) + " | ---: | ---: | ---: |",
    ]
    columns: dict[str, list[list[float]]] = {}  # per label: the seeds' returns at each budget
    for name in sorted({r["label"] for r in mine}):
        group = [r for r in mine if r["label"] == name]
        columns[name] = [[v for r in group if (v := value_at(r, b)) is not None] for b in budgets]
    medians = {name: [float(np.median(c)) if c else float("nan") for c in cs] for name, cs in columns.items()}
    frameskip = medians.get("TD3-frameskip")
    for name, values in medians.items():
        last = np.array(columns[name][-1])
        seeds = max(len(c) for c in columns[name])
        final = f"{last.mean():.0f} ± {last.std():.0f}" if len(last) else "-"
        ratio = f"{values[-1] / frameskip[-1]:.2f}x" if frameskip and name.startswith("MARS") else ""
        paper = str(PAPER.get(env, "")) if name == "MARS-TD3" else ""
        shown = " | ".join("-" if np.isnan(v) else f"{v:.0f}" for v in values)
        lines.append(f"| {name} | {seeds} | {shown} | {final} | {ratio} | {paper} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("sources", nargs="+", help="results.jsonl files; FILE@ENV where records lack env")
    parser.add_argument("--at", type=int, nargs="+", default=[300_000], help="budgets to read")
    parser.add_argument("--plot", type=Path, help="PNG with one panel of curves per environment")
    args = parser.parse_args()
    records = load(args.sources)
    envs = [e for e in ORDER if any(r["env"] == e for r in records)]
    for env in envs:
        print(f"### {env}, constant:8\n\n{table(records, env, sorted(args.at))}\n")
        for record in sorted((r for r in records if r["env"] == env), key=lambda r: (r["label"], r["seed"])):
            values = [value_at(record, b) for b in sorted(args.at)]
            shown = ", ".join(f"{v:.0f}" for v in values if v is not None)
            print(f"- {record['label']} seed {record['seed']}: {shown}")
        print()
    if args.plot:
        rows = {env: [r for r in records if r["env"] == env] for env in envs}
        panels = {f"{env} · constant:8": record_curves(rows[env], itemgetter("label")) for env in envs}
        plot_panels(panels, args.plot)


if __name__ == "__main__":
    main()
