"""A sweep's results as they arrive: `results.jsonl`, `results.md` and `curves.png`, each written atomically.

`results.jsonl` has one line per finished trial; when a trial was recorded twice (failed, then
finished on a rerun) the last line wins.
"""

from __future__ import annotations

import functools
import json
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from marskit.core.atomic import write_text_atomic
from marskit.core.extras import available, install_hint
from marskit.plots import plot_panels, record_curves

log = logging.getLogger(__name__)

RESULTS = "results.jsonl"
TABLES = "results.md"
CURVES = "curves.png"


def read_records(out: Path) -> dict[str, dict[str, Any]]:
    """The latest record of each trial in `out/results.jsonl` (a torn last line is ignored)."""
    file = Path(out) / RESULTS
    records: dict[str, dict[str, Any]] = {}
    if not file.is_file():
        return records
    for line in file.read_text().splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict) and "trial" in record:
            records[record["trial"]] = record
    return records


def write_records(out: Path, records: list[dict[str, Any]]) -> Path:
    text = "".join(json.dumps(record, sort_keys=True) + "\n" for record in records)
    return _write(Path(out) / RESULTS, text)


def method_label(record: dict[str, Any]) -> str:
    """MARS-TD3, TD3-frameskip, ...: the names the paper uses."""
    algo = record.get("algo", "td3").upper()
    return f"MARS-{algo}" if record["method"] == "mars" else f"{algo}-{record['method']}"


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


def groups(records: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Records per "ENV, SCHEDULE, STEPS environment steps"; ideal (no schedule) joins each of its env."""
    finished = [r for r in records if r.get("status") == "ok"]
    keys = sorted({(r["env"], r["schedule"], r["steps"]) for r in finished if r["schedule"] is not None})
    found: dict[str, list[dict[str, Any]]] = {}
    for env, schedule, steps in keys:
        found[f"{env}, {schedule}, {steps} environment steps"] = [
            r
            for r in finished
            if (r["env"], r["steps"]) == (env, steps) and r["schedule"] in (schedule, None)
        ]
    for env, steps in sorted({(r["env"], r["steps"]) for r in finished} - {(e, n) for e, _, n in keys}):
        found[f"{env}, every step, {steps} environment steps"] = [
            r for r in finished if (r["env"], r["steps"]) == (env, steps)
        ]
    return found


def variant_label(records: list[dict[str, Any]]) -> Callable[[dict[str, Any]], str]:
    """The method label, plus the overrides and the representation where the sweep varies them."""
    reps = {r["representation"] for r in records if r.get("representation")}

    def label(record: dict[str, Any]) -> str:
        parts = [method_label(record)]
        if record.get("overrides"):
            parts.append(" ".join(f"{k}={v}" for k, v in sorted(record["overrides"].items())))
        if len(reps) > 1 and record.get("representation"):
            parts.append(f"({record['representation']})")
        return " ".join(parts)

    return label


def write_report(out: Path, records: list[dict[str, Any]], plot: bool = True) -> tuple[Path, Path | None]:
    """`results.md` (one table per env, schedule and budget) and (if `plot`) `curves.png`, so far."""
    out = Path(out)
    found = groups(records)
    label = variant_label(records)
    failed = [r for r in records if r.get("status") == "failed"]
    sections = [f"## {title}\n\n{summary_table(group, label)}\n" for title, group in found.items()]
    if failed:
        sections.append(
            "## failed trials\n\n"
            + "".join(
                f"- {r['trial']}: {r.get('error', '?')}\n" for r in sorted(failed, key=lambda r: r["trial"])
            )
        )
    tables = _write(out / TABLES, "\n".join(sections) or "no finished trials yet\n")
    if plot and found and not available("matplotlib"):
        _warn_no_curves()
        plot = False
    return tables, (plot_records(found, label, out / CURVES) if found and plot else None)


@functools.cache
def _warn_no_curves() -> None:
    log.warning("no curves.png: matplotlib is not installed (%s)", install_hint("matplotlib"))


def plot_records(
    found: dict[str, list[dict[str, Any]]], label: Callable[[dict[str, Any]], str], out: Path
) -> Path:
    """Mean and std over seeds of each label's curve, one panel per group (runs may live elsewhere)."""
    panels = {title: record_curves(group, label) for title, group in found.items()}
    return plot_panels(panels, out)


def _write(file: Path, text: str) -> Path:
    file.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(file, text)
    return file
