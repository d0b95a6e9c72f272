"""Overhead of the FragmentaryInteraction executor against stepping the raw env k times by hand.

    python benchmarks/bench_wrapper.py --out docs/benchmarks/wrapper.md

Both sides play the same action sequences for the same intervals on the same env (Hopper-v5 with
`terminate_when_unhealthy=False`, so resets are rare and the loop measures steps, not resets).
The raw side gets its intervals drawn in advance, so the executor's sampling counts as overhead.
On a shared machine whole runs are dominated by the neighbours' load, so the two sides alternate
in short blocks (a few milliseconds each, swapping which goes first) and the report takes the
median over blocks of the paired ratio: both halves of a pair see the same load.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from marskit.envs import FragmentaryInteraction, make_env, make_fragmentary
from marskit.envs.fragmentary import schedule_seed
from marskit.envs.schedules import parse_schedule

ENV_ID = "Hopper-v5"
ENV_KWARGS = {"terminate_when_unhealthy": False}
SCHEDULES = ["constant:8", "uniform:10", "constant:1"]
Results = dict[str, dict[str, float]]


def time_raw(env: gym.Env, sequences: np.ndarray, intervals: list[int]) -> float:
    """Seconds to play the sequences by hand: the reference the executor is measured against."""
    start = time.perf_counter()
    for u, k in zip(sequences, intervals, strict=True):
        total = 0.0
        for j in range(k):
            _, reward, terminated, truncated, _ = env.step(u[min(j, len(u) - 1)])
            total += float(reward)
            if terminated or truncated:
                env.reset()
                break
    return time.perf_counter() - start


def time_wrapped(frag: gym.Env, sequences: np.ndarray) -> tuple[float, int]:
    """Seconds to play the sequences through the executor, and the env steps it executed."""
    steps = 0
    start = time.perf_counter()
    for u in sequences:
        _, _, terminated, truncated, info = frag.step(u)
        steps += info["executed_steps"]
        if terminated or truncated:
            frag.reset()
    return time.perf_counter() - start, steps


class NullEnv(gym.Env):
    """Hopper's spaces with no physics: what is left of a decision is the executor's own cost."""

    action_space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    observation_space = gym.spaces.Box(-np.inf, np.inf, (11,), dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return np.zeros(11), {}

    def step(self, action: np.ndarray):
        return np.zeros(11), 1.0, False, False, {}


def bench(spec: str, decisions: int, block: int, null: bool = False) -> dict[str, float]:
    if null:
        raw = NullEnv()
        frag: gym.Env = FragmentaryInteraction(NullEnv(), spec)
    else:
        raw = make_env(ENV_ID, **ENV_KWARGS)
        frag = make_fragmentary(ENV_ID, spec, **ENV_KWARGS)
    schedule = parse_schedule(spec)
    schedule.seed(schedule_seed(0))
    intervals = [schedule.sample() for _ in range(decisions)]
    rng = np.random.default_rng(0)
    sequences = rng.uniform(-1, 1, (decisions, *frag.action_space.shape)).astype(np.float32)
    frag.reset(seed=0)
    raw.reset(seed=0)
    ratios, raw_total, wrapped_total, steps = [], 0.0, 0.0, 0
    for i, start in enumerate(range(0, decisions, block)):
        part = slice(start, start + block)
        if i % 2:
            t_wrapped, executed = time_wrapped(frag, sequences[part])
            t_raw = time_raw(raw, sequences[part], intervals[part])
        else:
            t_raw = time_raw(raw, sequences[part], intervals[part])
            t_wrapped, executed = time_wrapped(frag, sequences[part])
        ratios.append(t_wrapped / t_raw)
        raw_total += t_raw
        wrapped_total += t_wrapped
        steps += executed
    ratios.sort()
    return {
        "steps": steps,
        "raw_us_per_step": 1e6 * raw_total / steps,
        "wrapped_us_per_step": 1e6 * wrapped_total / steps,
        "overhead_us_per_decision": 1e6 * (wrapped_total - raw_total) / decisions,
        "overhead_pct": 100 * (statistics.median(ratios) - 1),
        "q25_pct": 100 * (ratios[len(ratios) // 4] - 1),
        "q75_pct": 100 * (ratios[3 * len(ratios) // 4] - 1),
    }


def report(results: Results, null: Results, decisions: int, block: int) -> str:
    lines = [
        "# Executor overhead",
        "",
        f"`FragmentaryInteraction` on {ENV_ID} (`terminate_when_unhealthy=False`) against the raw",
        "env stepped k times by hand with the same actions and intervals.",
        f"{decisions} decisions per schedule, paired in blocks of {block} decisions: the overhead",
        "is the median over blocks of (executor time / raw time - 1), quartiles beside it.",
        f"{platform.machine()}, Python {platform.python_version()}, gymnasium {gym.__version__},",
        "on a shared machine (the wide quartiles are the neighbours' load, not the executor).",
        "",
        "Command: `python benchmarks/bench_wrapper.py --out docs/benchmarks/wrapper.md`",
        "",
        "| schedule | env steps | raw us/step | executor us/step | overhead (median) | quartiles |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for spec, r in results.items():
        lines.append(
            f"| `{spec}` | {r['steps']} | {r['raw_us_per_step']:.1f} | "
            f"{r['wrapped_us_per_step']:.1f} | {r['overhead_pct']:+.1f}% | "
            f"{r['q25_pct']:+.1f}% .. {r['q75_pct']:+.1f}% |"
        )
    lines += [
        "",
        "The executor's own cost, measured the same way on an env with Hopper's spaces and no",
        "physics (what a decision costs beyond its env steps):",
        "",
        "| schedule | executor us/decision |",
        "| --- | ---: |",
    ]
    for spec, r in null.items():
        lines.append(f"| `{spec}` | {r['overhead_us_per_decision']:.1f} |")
    lines += [
        "",
        "The target is under 10 % at the paper's interval (c = 8). `constant:1` (an observation",
        "every step) is the worst case: the per-decision cost is paid on every env step.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--schedules", nargs="+", default=SCHEDULES)
    parser.add_argument("--decisions", type=int, default=3000)
    parser.add_argument("--block", type=int, default=10, help="decisions per paired block")
    parser.add_argument("--out", type=Path, help="write the markdown table here as well")
    args = parser.parse_args()
    results = {spec: bench(spec, args.decisions, args.block) for spec in args.schedules}
    null = {spec: bench(spec, args.decisions, args.block, null=True) for spec in args.schedules}
    text = report(results, null, args.decisions, args.block)
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
