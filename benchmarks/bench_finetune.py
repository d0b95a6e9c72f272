"""Finetune speed: MARS-TD3 at constant:8 against stable-baselines3 TD3 stepping every step.

    python benchmarks/bench_finetune.py --steps 20000 --out docs/benchmarks/finetune.md

All runs share one process, one torch thread, the same network sizes (256, 256), batch size and
Hopper-v5; they run one after another in the same invocation so that the ratios compare like with
like. The bare update rate (TD3 updates/s on random batches) bounds what a loop of one update per
decision can reach: updates/s x 8 environment steps.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

BATCH = 256


def sb3_td3(steps: int) -> float:
    from stable_baselines3 import TD3

    model = TD3(
        "MlpPolicy",
        "Hopper-v5",
        learning_starts=1000,
        batch_size=BATCH,
        seed=0,
        verbose=0,
        policy_kwargs={"net_arch": [256, 256]},
        device="cpu",
    )
    started = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - started)


def marskit_run(method: str, representation: str | None, steps: int, updates: bool) -> float:
    from marskit.finetune import FinetuneConfig, finetune
    from marskit.learners import TD3Config

    config = FinetuneConfig(
        method=method,
        steps=steps,
        learning_starts=1000,
        eval_every=10 * steps,
        checkpoint_every=10 * steps,
        eval_episodes=1,
        representation_updates=updates,
        learner=TD3Config(batch_size=BATCH),
    )
    return finetune(representation, config, name=f"bench-{method}", device="cpu").env_steps_per_second


def bare_updates(seconds: float = 5.0) -> float:
    from marskit.learners import TD3, TD3Config

    learner = TD3(11, 9, TD3Config(batch_size=BATCH), torch.device("cpu"), 0)
    rng = np.random.default_rng(0)
    batch = {
        k: torch.as_tensor(rng.standard_normal((BATCH, *s)), dtype=torch.float32)
        for k, s in {"obs": (11,), "action": (9,), "reward": (), "next_obs": (11,), "discount": ()}.items()
    }
    count, started = 0, time.perf_counter()
    while time.perf_counter() - started < seconds:
        learner.update(batch)
        count += 1
    return count / (time.perf_counter() - started)


def representation() -> str:
    from marskit.data.collect import collect
    from marskit.representation import RepresentationConfig, pretrain

    collect("Hopper-v5", "random", steps=20_000, episodes=None, seed=0, dataset_id="bench/hopper-v0")
    return pretrain("bench/hopper-v0", RepresentationConfig(steps=2000), name="bench-rep", device="cpu").ref


def main() -> None:
    parser = argparse.ArgumentParser(description="MARS-TD3 speed against SB3 TD3")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    torch.set_num_threads(1)
    home = tempfile.mkdtemp(prefix="marskit-bench-")
    os.environ["MARSKIT_HOME"], os.environ["MINARI_DATASETS_PATH"] = home, f"{home}/minari"
    rep = representation()
    rows = {
        "stable-baselines3 TD3, every step": sb3_td3(args.steps),
        "marskit TD3 ideal, every step": marskit_run("ideal", None, args.steps, False),
        "marskit TD3-frameskip, constant:8": marskit_run("frameskip", None, args.steps, False),
        "marskit MARS-TD3, constant:8, no representation updates": marskit_run(
            "mars", rep, args.steps, False
        ),
        "marskit MARS-TD3, constant:8, with representation updates": marskit_run(
            "mars", rep, args.steps, True
        ),
    }
    updates = bare_updates()
    sb3 = rows["stable-baselines3 TD3, every step"]
    lines = [
        f"Hopper-v5, {args.steps} environment steps per run, batch {BATCH}, networks (256, 256), "
        "one torch thread, one process, run one after another.",
        "",
        "| run | env steps/s | vs SB3 TD3 | vs bare bound (updates/s x 8) |",
        "| --- | ---: | ---: | ---: |",
    ]
    for name, rate in rows.items():
        lines.append(f"| {name} | {rate:,.0f} | {rate / sb3:.1f}x | {rate / (8 * updates):.0%} |")
    lines += [
        "",
        f"Bare TD3 update rate: {updates:,.0f} updates/s, so the bound is {8 * updates:,.0f} env steps/s.",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.out:
        command = f"python benchmarks/bench_finetune.py --steps {args.steps}"
        args.out.write_text(f"# Finetune speed\n\n```\n{command}\n```\n\n{text}")


if __name__ == "__main__":
    main()
