"""TD3 gradient updates per second: marskit's TD3 against stable-baselines3's TD3 train step.

    python benchmarks/bench_update.py --out docs/benchmarks/updates.md

Both sides do the same work per update: sample a minibatch from their own replay buffer (10k
random transitions, Hopper-sized: obs 11, action 3), one twin-critic step, and every second
update the actor step and the soft target update; 256x256 MLPs, Adam, CPU. The sides alternate
in short blocks (swapping which goes first) and the report takes the median over blocks of each
rate and of the paired ratio, so that a neighbour's load hits both halves of a pair alike.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import TD3 as SB3TD3
from stable_baselines3.common.logger import configure

from marskit.learners import TD3, ReplayBuffer, TD3Config, off_policy_fields

OBS_DIM, ACT_DIM, ROWS = 11, 3, 10_000
CPU = torch.device("cpu")
NOTES = """## Where the time goes
At 256x256 the update is bound by the matrix products: under `torch.profiler`, `bmm`, `baddbmm`,
`addmm` and `mm` take more than half of marskit's update time, so a leaner Python path can only
win back the rest. marskit's share of it: the twin critics are one batched module (stacked weights,
one `baddbmm` per layer for both critics), Adam is fused (one kernel per optimiser step), the
target update is one `torch._foreach_lerp_`, the actor's loss back-propagates into the actor's
weights only (`backward(inputs=...)`: no critic weight gradients that would be thrown away), the
metrics leave the device in one `tolist()`, and a minibatch is one gather from a single
(capacity, width) array instead of one per field. The numbers come from a 2-core machine shared
with other jobs; the paired ratio is the figure to trust, the absolute rates move with the load.
"""


class BoxEnv(gym.Env):
    """Only the spaces matter: SB3 needs an env to build its policy and buffer."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), dtype=np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return np.zeros(OBS_DIM, dtype=np.float32), {}

    def step(self, action: np.ndarray):
        return np.zeros(OBS_DIM, dtype=np.float32), 0.0, False, False, {}


def random_rows(seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "obs": rng.normal(size=(ROWS, OBS_DIM)).astype(np.float32),
        "action": rng.uniform(-1, 1, size=(ROWS, ACT_DIM)).astype(np.float32),
        "reward": rng.normal(size=ROWS).astype(np.float32),
        "next_obs": rng.normal(size=(ROWS, OBS_DIM)).astype(np.float32),
        "discount": np.full(ROWS, 0.99, dtype=np.float32),
    }


def marskit_step(batch_size: int) -> Callable[[int], None]:
    rows = random_rows(0)
    buffer = ReplayBuffer(ROWS, off_policy_fields(OBS_DIM, ACT_DIM), seed=0)
    buffer.add_batch(**rows)
    td3 = TD3(OBS_DIM, ACT_DIM, TD3Config(batch_size=batch_size), CPU, seed=0)

    def run(n: int) -> None:
        for _ in range(n):
            td3.update(buffer.sample(batch_size, CPU))

    return run


def sb3_step(batch_size: int) -> Callable[[int], None]:
    model = SB3TD3(
        "MlpPolicy",
        BoxEnv(),
        learning_rate=3e-4,
        buffer_size=ROWS,
        batch_size=batch_size,
        policy_delay=2,
        policy_kwargs={"net_arch": [256, 256]},
        device="cpu",
        seed=0,
    )
    model.set_logger(configure(None, []))
    rows, buffer = random_rows(0), model.replay_buffer
    buffer.observations[:, 0] = rows["obs"]
    buffer.next_observations[:, 0] = rows["next_obs"]
    buffer.actions[:, 0] = rows["action"]
    buffer.rewards[:, 0] = rows["reward"]
    buffer.dones[:, 0] = 0.0
    buffer.full = True
    return lambda n: model.train(gradient_steps=n, batch_size=batch_size)


def measure(threads: int, batch_size: int, blocks: int, block: int) -> dict[str, float]:
    """Median updates/s of each side and of their paired ratio over alternating blocks."""
    torch.set_num_threads(threads)
    sides = {"marskit": marskit_step(batch_size), "sb3": sb3_step(batch_size)}
    for run in sides.values():
        run(20)  # warm-up: first-call allocations and kernel selection
    rates: dict[str, list[float]] = {name: [] for name in sides}
    for i in range(blocks):
        order = list(sides) if i % 2 == 0 else list(reversed(sides))
        for name in order:
            start = time.perf_counter()
            sides[name](block)
            rates[name].append(block / (time.perf_counter() - start))
    print(f"threads {threads} batch {batch_size}: done", file=sys.stderr, flush=True)
    ratios = [m / s for m, s in zip(rates["marskit"], rates["sb3"], strict=True)]
    return {
        "marskit": statistics.median(rates["marskit"]),
        "sb3": statistics.median(rates["sb3"]),
        "ratio": statistics.median(ratios),
    }


def report(results: dict[tuple[int, int], dict[str, float]], command: str, load_start: float) -> str:
    lines = [
        "| torch threads | batch | marskit TD3 updates/s | SB3 TD3 updates/s | marskit / SB3 |",
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    for (threads, batch), r in results.items():
        lines.append(f"| {threads} | {batch} | {r['marskit']:.0f} | {r['sb3']:.0f} | {r['ratio']:.2f}x |")
    machine = (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} logical CPUs, "
        f"1-minute load average {load_start:.1f} at the start and {os.getloadavg()[0]:.1f} "
        f"at the end; torch {torch.__version__}, "
        f"stable-baselines3 {stable_baselines3.__version__}, Python {platform.python_version()}"
    )
    method = " ".join(__doc__.split("\n\n", 2)[2].split())
    return "\n".join(
        [
            "# TD3 update speed: marskit against stable-baselines3",
            "",
            method,
            "",
            *lines,
            "",
            f"Machine: {machine}.",
            "",
            f"Reproduce: `{command}`",
            "",
            NOTES,
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=16, help="alternating blocks per setting")
    parser.add_argument("--block", type=int, default=50, help="updates per block")
    parser.add_argument("--out", type=Path, help="write the markdown table here")
    args = parser.parse_args()
    load_start = os.getloadavg()[0]
    results = {
        (threads, batch): measure(threads, batch, args.blocks, args.block)
        for threads in (1, 2)
        for batch in (128, 256)
    }
    command = f"python benchmarks/bench_update.py --blocks {args.blocks} --block {args.block}"
    text = report(results, command, load_start)
    if args.out:
        args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
