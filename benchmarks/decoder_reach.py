"""What a representation's decoder can play: actions decoded from uniform latent actions.

    python benchmarks/decoder_reach.py hopper-c8 hopper-c8-bound_percentiles0_100 hopper-c8-latent_dim24

(the representations that `benchmarks/learning.py` pretrained for experiments 8 and 11).

For each representation ref and each probe state (the Hopper-v5 start state of seed 0, and that
state moved higher, tilted and faster, as in a hop) it decodes 2,000 uniform latent actions and
reports the mean |a| of the decoded actions, the share of actions above 0.8 in magnitude (a hopping
policy pushes near the bounds), and the spread of the decoded sequences over the latent actions
(the std per action element, averaged: 0 = the latent no longer steers the decoder there).
Below the table: the data's standard deviation of the height and the torso angle (the statistics
the representation standardises its states with) and the mean half width of the latent bounds.
Numbers of experiments 8, 11 and 13 in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from marskit.envs.make import make_env
from marskit.representation import load_representation

SAMPLES = 2_000
# (height, torso angle, every velocity) added to the start state
PROBES = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.2, 0.2, 0.0), (0.0, 0.0, 2.0), (-0.2, 0.3, 3.0)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("refs", nargs="+", help="representation refs (Hopper-v5)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    start, _ = make_env("Hopper-v5").reset(seed=0)
    print(
        "| representation | probe (dz, dangle, dvel) | mean abs a | share abs a > 0.8 | spread over latents |"
    )
    print("| --- | --- | ---: | ---: | ---: |")
    spreads = []
    for ref in args.refs:
        rep = load_representation(ref, device="cpu")
        std = rep.model.state_std
        half = rep.model.latent_half_width.mean()
        spreads.append(f"{ref}: height {std[0]:.3f}, torso angle {std[1]:.3f}; latent half width {half:.2f}")
        latents = np.random.default_rng(0).uniform(-1, 1, (SAMPLES, rep.latent_dim + 1)).astype(np.float32)
        for dz, dangle, dvel in PROBES:
            state = start.astype(np.float32).copy()
            state[0] += dz
            state[1] += dangle
            state[5:] += dvel
            actions = rep.decode(np.repeat(state[None], SAMPLES, 0), latents)
            print(
                f"| {ref} | {dz}, {dangle}, {dvel} | {np.abs(actions).mean():.2f} "
                f"| {(np.abs(actions) > 0.8).mean():.3f} | {actions.std(0).mean():.3f} |"
            )
    print(
        "\nstate std of the pretraining data (standardisation), mean latent half width:\n"
        + "\n".join(spreads)
    )


if __name__ == "__main__":
    main()
