"""Ablation of the sc-VAE on uniform-random Hopper-v5 data, c = 8 (docs/benchmarks/representation.md).

    python benchmarks/ablation_representation.py --env-steps 100000 --steps 6000 --threads 1

Each variant is pretrained with the same data, seed and step budget; the table reports on the
validation episodes: the relative reconstruction error of encode -> decode (posterior means,
no bounds), the same through the latent bounds (Representation.encode -> decode, what a policy can
reach), the mean |a| of decoded vs data actions, and how far a_eta moves the decoded eta
(eta of decode(a_eta = +1) minus eta of decode(a_eta = -1), same a_z and state: 0 = eta ignored).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from marskit.artifacts import ArtifactStore
from marskit.data.episodes import Episode
from marskit.data.windows import Windows, make_windows, transition_scale
from marskit.envs.make import describe_spaces, make_env
from marskit.representation import RepresentationConfig, load_representation, pretrain_episodes

VARIANTS: list[tuple[str, dict[str, Any]]] = [
    ("c-VAE (no scale, no dynamics)", {"use_scale": False, "use_dynamics": False}),
    ("+ scale (eta, zeta)", {"use_dynamics": False}),
    ("+ dynamics", {"use_scale": False}),
    ("full sc-VAE, sum / 0.05 (default)", {}),
    ("full sc-VAE, sum / 0.01", {"kl_weight": 0.01}),
    ("full sc-VAE, sum / 0.5", {"kl_weight": 0.5}),
    ("full sc-VAE, mean / 0.5 (paper)", {"reduction": "mean", "kl_weight": 0.5}),
    ("full sc-VAE, sum / 0.05, linear head + clip", {"action_head": "linear"}),
    ("full sc-VAE, sum / 0.05, beta 1", {"beta": 1.0}),
    ("full sc-VAE, sum / 0.05, beta 0.5", {"beta": 0.5}),
    ("full sc-VAE, sum / 0.05, latent 16", {"latent_dim": 16}),
    ("full sc-VAE, sum / 0.05, latent 24", {"latent_dim": 24}),
]


def random_hopper(steps: int, seed: int) -> tuple[list[Episode], dict[str, Any]]:
    """Uniform-random actions, the warm-up data of Algorithm 1."""
    env = make_env("Hopper-v5")
    rng = np.random.default_rng(seed)
    episodes, obs = [], env.reset(seed=seed)[0]
    rows: dict[str, list[Any]] = {k: [] for k in "oartu"}
    rows["o"].append(obs)
    for _ in range(steps):
        action = rng.uniform(-1, 1, 3).astype(np.float32)
        obs, reward, terminated, truncated, _ = env.step(action)
        for key, value in zip("oartu", (obs, action, reward, terminated, truncated), strict=True):
            rows[key].append(value)
        if terminated or truncated:
            episodes.append(Episode(*(np.array(rows[k]) for k in "oartu")))
            rows = {k: [] for k in "oartu"}
            rows["o"].append(env.reset()[0])
    return episodes, describe_spaces(env, "Hopper-v5")


def bounded_metrics(ref: Path, val: Windows) -> dict[str, float]:
    """Error through the latent bounds and the eta response, on the validation windows."""
    rep = load_representation(ref)
    batch = val.batch(np.arange(min(len(val), 20_000)))
    latent = rep.encode(batch.actions, batch.states)
    decoded = rep.decode(batch.states[:, 0], latent)
    variance = batch.actions.reshape(len(latent), -1).var(0).mean()
    bounded = float(((decoded - batch.actions) ** 2).mean() / variance)
    low, high = latent.copy(), latent.copy()
    low[:, -1], high[:, -1] = -1.0, 1.0
    eta_low = transition_scale(rep.decode(batch.states[:, 0], low), val.low, val.high)[0]
    eta_high = transition_scale(rep.decode(batch.states[:, 0], high), val.low, val.high)[0]
    return {"bounded_error": bounded, "eta_response": float((eta_high - eta_low).mean())}


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    episodes, environment = random_hopper(args.env_steps, args.seed)
    base = RepresentationConfig(
        steps=args.steps, seed=args.seed, eval_interval=args.steps, checkpoint_interval=args.steps
    )
    windows = make_windows(
        episodes, base.interval, np.array(environment["action_low"]), np.array(environment["action_high"])
    )
    val = windows.split(base.val_fraction, base.seed)[1]
    parent = {"type": "dataset", "id": "random-hopper", "fingerprint": "-"}
    rows = []
    for index, (label, overrides) in enumerate(VARIANTS):
        if args.only and index not in args.only:
            continue
        config = replace(base, **overrides)
        started = time.perf_counter()
        artifact = pretrain_episodes(
            episodes,
            environment,
            [parent],
            config,
            name="ablation",
            device="cpu",
            store=ArtifactStore(Path(args.home) / "a"),
        )
        metrics = artifact.manifest["metrics"]
        row = {
            "variant": label,
            "seconds": time.perf_counter() - started,
            "relative_error": metrics["validation/relative_error"],
            "decoded_abs": metrics["validation/decoded_abs_action"],
            "data_abs": metrics["validation/data_abs_action"],
            **bounded_metrics(artifact.path, val),
        }
        rows.append(row)
        print(
            f"| {label} | {row['relative_error']:.3f} | {row['bounded_error']:.3f} | "
            f"{row['decoded_abs']:.2f} / {row['data_abs']:.2f} | {row['eta_response']:+.3f} | "
            f"{row['seconds']:.0f} |",
            flush=True,
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-steps", type=int, default=100_000)
    parser.add_argument("--steps", type=int, default=6_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", type=int, nargs="*", help="indices into VARIANTS (default all)")
    parser.add_argument("--threads", type=int, default=1)  # 2 threads crawl on a shared CPU
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as home:
        os.environ["MARSKIT_HOME"] = home
        args.home = home
        print(
            f"Hopper-v5 random, {args.env_steps} env steps, c = 8, {args.steps} gradient steps, "
            f"batch 128, lr 1e-4, seed {args.seed}"
        )
        print(
            "| variant | relative error | through bounds | mean abs a (decoded / data) | eta response | s |"
        )
        print("| --- | ---: | ---: | ---: | ---: | ---: |")
        run(args)


if __name__ == "__main__":
    main()
