"""Collection speed: `marskit collect` against stepping the raw env by hand, on Hopper-v5.

    python benchmarks/bench_collect.py --out docs/benchmarks/collect.md

1. Loop overhead: the collection loop (random policy, preallocated episode arrays) against a bare
   `env.step` loop playing pre-drawn actions, both resetting at every episode end. On a shared
   machine the two alternate in short blocks and the report takes the median paired ratio.
2. End to end: `collect(...)` with 1 and 2 processes, including process start, the Minari write
   and the summary, each repeat paired with a raw loop of the same number of steps.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from marskit.data.collect import collect
from marskit.data.policies import make_policy
from marskit.data.rollout import Budget, run_episodes
from marskit.envs.make import make_env

ENV_ID = "Hopper-v5"


def time_raw(env, actions: np.ndarray) -> float:
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - start


def time_loop(env, steps: int, seed: int) -> float:
    policy = make_policy("random", env, np.random.default_rng(seed))
    start = time.perf_counter()
    run_episodes(env, policy, Budget(steps=steps), env_seed=seed)
    return time.perf_counter() - start


def loop_overhead(blocks: int, block_steps: int) -> dict[str, float]:
    env = make_env(ENV_ID)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    ratios, raw_rates, loop_rates = [], [], []
    for block in range(blocks):
        actions = rng.uniform(-1, 1, (block_steps, 3)).astype(np.float32)
        pair = [
            ("raw", lambda a=actions: time_raw(env, a)),
            ("loop", lambda b=block: time_loop(env, block_steps, b)),
        ]
        if block % 2:
            pair.reverse()
        times = {name: run() for name, run in pair}
        raw_rates.append(block_steps / times["raw"])
        loop_rates.append(block_steps / times["loop"])
        ratios.append(times["raw"] / times["loop"])
    return {
        "raw": statistics.median(raw_rates),
        "loop": statistics.median(loop_rates),
        "ratio": statistics.median(ratios),
    }


def end_to_end(steps: int, repeats: int) -> dict[str, float]:
    """`collect` with 1 and 2 processes, each repeat paired with a raw loop of the same steps."""
    env = make_env(ENV_ID)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 3)).astype(np.float32)
    rates: dict[str, list[float]] = {"raw": [], "one": [], "two": []}
    for repeat in range(repeats):
        runs = {
            "raw": lambda: time_raw(env, actions),
            "one": lambda r=repeat: time_collect(steps, 1, f"one-{r}"),
            "two": lambda r=repeat: time_collect(steps, 2, f"two-{r}"),
        }
        order = list(runs)[repeat % 3 :] + list(runs)[: repeat % 3]
        for name in order:
            rates[name].append(steps / runs[name]())
    result = {name: statistics.median(values) for name, values in rates.items()}
    result["one/raw"] = statistics.median(o / r for o, r in zip(rates["one"], rates["raw"], strict=True))
    result["two/one"] = statistics.median(t / o for t, o in zip(rates["two"], rates["one"], strict=True))
    return result


def time_collect(steps: int, num_envs: int, tag: str) -> float:
    start = time.perf_counter()
    collect(
        ENV_ID, "random", steps=steps, episodes=None, seed=0, dataset_id=f"bench/{tag}-v0", num_envs=num_envs
    )
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=20)
    parser.add_argument("--block-steps", type=int, default=5000)
    parser.add_argument("--steps", type=int, default=30_000, help="steps of the end-to-end runs")
    parser.add_argument("--repeats", type=int, default=3, help="end-to-end repeats (median)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    os.environ["MINARI_DATASETS_PATH"] = tempfile.mkdtemp(prefix="bench-collect-")
    load = os.getloadavg()[0]
    # first, before any pool exists: what a fresh `marskit collect --num-envs 2` pays to start
    fixed = time_collect(200, 2, "fixed-two") - time_collect(200, 1, "fixed-one")
    overhead = loop_overhead(args.blocks, args.block_steps)
    e2e = end_to_end(args.steps, args.repeats)
    lines = [
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
        f"load average before the run {load:.1f}",
        "",
        "| measurement | steps/s |",
        "| --- | --- |",
        f"| raw `env.step` loop ({args.blocks} blocks of {args.block_steps}) | {overhead['raw']:,.0f} |",
        f"| collection loop, random policy (same blocks) | {overhead['loop']:,.0f} |",
        f"| collection loop / raw (median paired ratio) | {overhead['ratio']:.0%} |",
        f"| raw `env.step` loop, {args.steps:,} steps (paired with the next rows) | {e2e['raw']:,.0f} |",
        f"| `collect` end to end, 1 process | {e2e['one']:,.0f} ({e2e['one/raw']:.0%} of raw) |",
        f"| `collect` end to end, 2 processes | {e2e['two']:,.0f} ({e2e['two/one']:.2f}x 1 process) |",
        "",
        f"Fixed start-up cost of a fresh 2-process collection (forkserver, imports, envs): {fixed:.2f} s.",
    ]
    print("\n".join(lines))
    if args.out:
        text = args.out.read_text() if args.out.exists() else ""
        marker = "<!-- results -->"
        head = text.split(marker)[0] if marker in text else text
        args.out.write_text(head + marker + "\n" + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
