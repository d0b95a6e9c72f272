"""Latency of one decision: the exported modules (TorchScript, ONNX) against `policy.act`.

    python benchmarks/bench_export.py --out docs/benchmarks/export.md

Policies at the default sizes (actor 256-256, sc-VAE hidden 256, latent_dim 8, interval 8, Hopper-v5)
with seeded, untrained weights (latency does not depend on the values): MARS and frameskip. Each
variant is timed on the same numpy observations, input conversion included, one torch / onnxruntime
thread; the median over rounds (the variants take turns) of the mean of `--calls` calls, in
microseconds.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch


def timed(fns: dict[str, Callable[[], object]], calls: int, rounds: int) -> dict[str, float]:
    """Median over rounds of the mean time of one call, in microseconds; the variants take turns
    in every round, so a neighbour's load falls on all of them alike."""
    for fn in fns.values():
        for _ in range(max(10, calls // 10)):
            fn()
    samples: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            start = time.perf_counter()
            for _ in range(calls):
                fn()
            samples[name].append((time.perf_counter() - start) / calls * 1e6)
    return {name: statistics.median(values) for name, values in samples.items()}


def build_policies(home: Path) -> dict[str, str]:
    """A MARS and a frameskip policy at the default sizes, stored under `home`."""
    os.environ["MARSKIT_HOME"] = str(home)
    from marskit.deploy.sb3 import save_actor_policy
    from marskit.envs import describe_spaces, make_env
    from marskit.learners.networks import Actor, cpu_tensors
    from marskit.representation import Representation
    from marskit.representation.model import ModelConfig

    environment = describe_spaces(make_env("Hopper-v5"), "Hopper-v5")
    config = ModelConfig(8, 8, 256, 11, 3, True, True, "tanh")
    rep = Representation.create(config, -np.ones(3), np.ones(3), seed=0)
    rep_ref = rep.save("bench-rep", config={}, metrics={}, parents=[], environment=environment).ref
    refs = {}
    for method, outputs in (("mars", 9), ("frameskip", 3)):
        actor = cpu_tensors(Actor(11, outputs, [256, 256], torch.Generator().manual_seed(1)))
        refs[method] = save_actor_policy(
            actor,
            env_id="Hopper-v5",
            name=f"bench-{method}",
            method=method,
            algo="td3",
            representation=rep_ref if method == "mars" else None,
            schedule="constant:8",
        ).ref
    return refs


def runners(ref: str, folder: Path) -> dict[str, Callable[[np.ndarray], np.ndarray]]:
    import onnxruntime

    from marskit import load_policy
    from marskit.deploy.export import export_policy

    policy = load_policy(ref)
    export_policy(ref, "torchscript", folder / f"{ref}.pt")
    export_policy(ref, "onnx", folder / f"{ref}.onnx")
    module = torch.jit.load(str(folder / f"{ref}.pt"))
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    session = onnxruntime.InferenceSession(str(folder / f"{ref}.onnx"), options, ["CPUExecutionProvider"])
    return {
        "policy.act": policy.act,
        "TorchScript": lambda obs: module(torch.from_numpy(obs)).numpy(),
        "ONNX (onnxruntime)": lambda obs: session.run(None, {"obs": obs})[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000, help="calls per round (batch 64: a tenth)")
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--out", type=Path, default=None, help="write the table here as markdown")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows, speedups = [], {"TorchScript": [], "ONNX (onnxruntime)": []}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for method, ref in build_policies(folder / "home").items():
            run = runners(ref, folder)
            for batch in (1, 64):
                obs = np.random.default_rng(0).normal(size=(batch, 11)).astype(np.float32)
                calls = args.calls if batch == 1 else max(1, args.calls // 10)
                times = timed({n: (lambda f=f, x=obs: f(x)) for n, f in run.items()}, calls, args.rounds)
                base = times.pop("policy.act")
                cells = [f"{base:.1f}"] + [f"{t:.1f} ({base / t:.1f}x)" for t in times.values()]
                rows.append(f"| {method} | {batch} | " + " | ".join(cells) + " |")
                for name, t in times.items():
                    if batch == 1:
                        speedups[name].append(base / t)
    load = os.getloadavg()[0]
    goal = ", ".join(f"{name} {min(v):.1f}x to {max(v):.1f}x" for name, v in speedups.items())
    lines = [
        f"{platform.machine()}, {os.cpu_count()} cores (load average {load:.1f} while it ran), "
        f"Python {platform.python_version()}, torch {torch.__version__}, "
        f"onnxruntime {__import__('onnxruntime').__version__}, one thread.",
        "",
        "| policy | batch | policy.act us | TorchScript us (speed-up) | ONNX us (speed-up) |",
        "| --- | ---: | ---: | ---: | ---: |",
        *rows,
        "",
        f"Speed-up over `policy.act` at batch 1 (goal: at least 3x): {goal}.",
    ]
    table = "\n".join(lines)
    print(table)
    if args.out is not None:
        about = __doc__.split("\n\n", 2)[2]
        command = "python benchmarks/bench_export.py --out docs/benchmarks/export.md"
        text = f"# Exported policies: latency of one decision\n\n{about}\nCommand: `{command}`\n\n{table}\n"
        args.out.write_text(text)


if __name__ == "__main__":
    main()
