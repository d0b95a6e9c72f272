"""A structured, task-agnostic collection policy: segments of several families of action signals.

`mix` (every family) or `mix:hold,bangbang,...` plays, per episode, consecutive segments of 8 to 64
steps, each drawn from one family at random (per joint, in the normalised box [-1, 1]):
- uniform: i.i.d. uniform actions;
- hold: each joint holds a uniform value for 1 to 32 steps, then draws a new one (its own times);
- bangbang: each joint at +-1, switching sign at random steps (probability 1/8 per step);
- sine: amplitude in [0.5, 1], frequency in [0.02, 0.5] cycles per step, random phase, per joint;
- colored: pink (1/f) noise with std half the range, clipped.
It carries no task knowledge: the point is that an 8-step window of the data holds the kinds of
sequences a controller plays (held actions as frameskip plays them, switches, oscillations), not
only i.i.d. noise that no small latent can keep.
"""

from __future__ import annotations

import colorednoise
import gymnasium as gym
import numpy as np

from marskit.data.block import BlockPolicy
from marskit.errors import DatasetError

FAMILIES = ("uniform", "hold", "bangbang", "sine", "colored")
SEGMENT = (8, 64)
HOLD_MAX = 32
SWITCH_PROBABILITY = 0.125


def parse_families(spec: str) -> tuple[str, ...]:
    """`mix` -> every family; `mix:hold,sine` -> those; unknown names raise DatasetError."""
    _, _, rest = spec.partition(":")
    names = tuple(n.strip() for n in rest.split(",") if n.strip()) if rest else FAMILIES
    unknown = [n for n in names if n not in FAMILIES]
    if unknown or not names:
        raise DatasetError(
            f"policy {spec!r}: unknown family {', '.join(unknown) or '(none)'}; "
            f"use mix or mix:NAME,NAME with names from {', '.join(FAMILIES)}"
        )
    return names


def segment(family: str, n: int, act_dim: int, rng: np.random.Generator) -> np.ndarray:
    """n steps (n, act_dim) of one family in the normalised box."""
    if family == "uniform":
        return rng.uniform(-1.0, 1.0, (n, act_dim))
    if family == "hold":
        out = np.empty((n, act_dim))
        for joint in range(act_dim):
            t = 0
            while t < n:
                length = int(rng.integers(1, HOLD_MAX + 1))
                out[t : t + length, joint] = rng.uniform(-1.0, 1.0)
                t += length
        return out
    if family == "bangbang":
        switches = rng.random((n, act_dim)) < SWITCH_PROBABILITY
        return rng.choice([-1.0, 1.0], (1, act_dim)) * np.where(np.cumsum(switches, 0) % 2 == 1, -1.0, 1.0)
    if family == "sine":
        amplitude = rng.uniform(0.5, 1.0, act_dim)
        frequency = rng.uniform(0.02, 0.5, act_dim)
        phase = rng.uniform(0.0, 2 * np.pi, act_dim)
        return amplitude * np.sin(2 * np.pi * frequency * np.arange(n)[:, None] + phase)
    if family == "colored":
        return colorednoise.powerlaw_psd_gaussian(1.0, (act_dim, max(n, 2)), random_state=rng).T[:n]
    raise DatasetError(f"unknown family {family!r}")


class MixPolicy(BlockPolicy):
    """Plays a pre-generated block of mixed segments; a new block per episode (and when one runs out)."""

    def __init__(
        self, space: gym.spaces.Box, rng: np.random.Generator, block: int, families: tuple[str, ...]
    ) -> None:
        super().__init__(space, rng, block)
        self.families = families

    def _generate(self, n: int) -> np.ndarray:
        parts, total = [], 0
        while total < n:
            length = int(self.rng.integers(SEGMENT[0], SEGMENT[1] + 1))
            family = self.families[int(self.rng.integers(len(self.families)))]
            parts.append(segment(family, length, len(self.low), self.rng))
            total += length
        normalised = np.clip(np.concatenate(parts)[:n], -1.0, 1.0)
        return ((self.high + self.low) / 2 + (self.high - self.low) / 2 * normalised).astype(np.float32)
