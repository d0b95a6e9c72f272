"""Pretraining throughput of the sc-VAE in windows/s (sample + one Adam step), CPU.

    python benchmarks/bench_pretrain.py --threads 2 --batch-sizes 128 256 --seconds 10

Data: synthetic episodes with Hopper-v5's sizes (obs 11, act 3), c = 8, the default model
(hidden 256, latent 8). Speed does not depend on the values, so no simulator is needed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from marskit.data.episodes import Episode
from marskit.data.windows import make_windows
from marskit.representation import (
    ModelConfig,
    Representation,
    RepresentationConfig,
    RepresentationTrainer,
)

OBS_DIM, ACT_DIM = 11, 3


def synthetic_episodes(count: int, length: int, seed: int = 0) -> list[Episode]:
    rng = np.random.default_rng(seed)
    return [
        Episode(
            rng.normal(size=(length + 1, OBS_DIM)),
            rng.uniform(-1, 1, (length, ACT_DIM)).astype(np.float32),
            np.zeros(length),
            np.zeros(length, dtype=bool),
            np.zeros(length, dtype=bool),
        )
        for _ in range(count)
    ]


def measure(batch_size: int, seconds: float, config: RepresentationConfig) -> dict[str, float]:
    """Windows per second of `trainer.sample` + `trainer.step` over about `seconds`."""
    low, high = -np.ones(ACT_DIM), np.ones(ACT_DIM)
    windows = make_windows(synthetic_episodes(2000, 50), config.interval, low, high)
    shape = ModelConfig(
        config.interval,
        config.latent_dim,
        config.hidden,
        OBS_DIM,
        ACT_DIM,
        config.use_scale,
        config.use_dynamics,
        config.action_head,
    )
    trainer = RepresentationTrainer(Representation.create(shape, low, high, 0), config, "cpu", 0)
    for _ in range(20):  # warm-up: allocator, optimiser state
        trainer.step(trainer.sample(windows, batch_size))
    steps, sample_time, start, cpu_start = 0, 0.0, time.perf_counter(), time.process_time()
    while time.perf_counter() - start < seconds:
        t0 = time.perf_counter()
        batch = trainer.sample(windows, batch_size)
        sample_time += time.perf_counter() - t0
        trainer.step(batch)
        steps += 1
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return {
        "batch_size": batch_size,
        "steps_per_s": steps / elapsed,
        "windows_per_s": steps * batch_size / elapsed,
        "sample_share": sample_time / elapsed,
        "cpu_ms_per_step": cpu / steps * 1e3,  # CPU time of all threads: robust to other load
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[128, 256])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--hidden", type=int, default=256)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    config = RepresentationConfig(hidden=args.hidden)
    print(f"torch {torch.__version__}, {args.threads} threads, hidden {args.hidden}, c = 8")
    print("| batch | steps/s | windows/s | share in sampling | CPU ms per step |")
    print("| ---: | ---: | ---: | ---: | ---: |")
    for batch_size in args.batch_sizes:
        r = measure(batch_size, args.seconds, config)
        print(
            f"| {batch_size} | {r['steps_per_s']:,.0f} | {r['windows_per_s']:,.0f} | "
            f"{r['sample_share']:.0%} | {r['cpu_ms_per_step']:.2f} |"
        )


if __name__ == "__main__":
    main()
