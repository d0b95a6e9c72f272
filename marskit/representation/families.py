"""Reference action sequences with the states they actually produce, for the reconstruction test.

Each window starts from the state after a short uniform-random prefix (0 to PREFIX steps from a
seeded reset), then plays one c-step reference sequence and records s_t .. s_{t+c}, so an encoder
that reads the future states sees the states these actions cause. Families (per joint, in the
normalised box, mapped into the action bounds):
- constant: one value per joint held for the whole window;
- bangbang: +-1 per joint, switching sign at random steps (each step switches with probability 1/4);
- sine: amplitude in [0.5, 1], frequency in [0.02, 0.5] cycles per step, random phase.
"""

from __future__ import annotations

import numpy as np

from marskit.envs import make_env

PREFIX = 24
SWITCH_PROBABILITY = 0.25
FAMILIES = ("constant", "bangbang", "sine")


def reference_sequences(family: str, n: int, c: int, act_dim: int, rng: np.random.Generator) -> np.ndarray:
    """n sequences (n, c, act_dim) of `family` in the normalised box [-1, 1]."""
    if family == "constant":
        return np.repeat(rng.uniform(-1.0, 1.0, (n, 1, act_dim)), c, axis=1)
    if family == "bangbang":
        start = rng.choice([-1.0, 1.0], (n, 1, act_dim))
        switches = rng.random((n, c, act_dim)) < SWITCH_PROBABILITY
        switches[:, 0] = False
        return start * np.where(np.cumsum(switches, axis=1) % 2 == 1, -1.0, 1.0)
    if family == "sine":
        amplitude = rng.uniform(0.5, 1.0, (n, 1, act_dim))
        frequency = rng.uniform(0.02, 0.5, (n, 1, act_dim))
        phase = rng.uniform(0.0, 2 * np.pi, (n, 1, act_dim))
        steps = np.arange(c)[None, :, None]
        return amplitude * np.sin(2 * np.pi * frequency * steps + phase)
    raise ValueError(f"unknown family {family!r}; one of {', '.join(FAMILIES)}")


def simulate_families(
    env_id: str, c: int, low: np.ndarray, high: np.ndarray, n: int, seed: int
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every family's (actions (m, c, A), states (m, c + 1, O)); windows cut by a termination are dropped."""
    env = make_env(env_id)
    rng = np.random.default_rng(seed)
    centre, half = (high + low) / 2, (high - low) / 2
    found: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    episode = 0
    for family in FAMILIES:
        sequences = (centre + half * reference_sequences(family, n, c, len(low), rng)).astype(np.float32)
        kept_actions, kept_states = [], []
        for sequence in sequences:
            obs, _ = env.reset(seed=seed + episode)
            episode += 1
            alive = True
            for _ in range(int(rng.integers(0, PREFIX + 1))):
                obs, _, terminated, truncated, _ = env.step(rng.uniform(low, high).astype(np.float32))
                alive = not (terminated or truncated)
                if not alive:
                    break
            states = [obs]
            for action in sequence:
                if not alive:
                    break
                obs, _, terminated, truncated, _ = env.step(action)
                states.append(obs)
                alive = not (terminated or truncated)
            if len(states) == c + 1:
                kept_actions.append(sequence)
                kept_states.append(np.asarray(states, dtype=np.float32))
        if kept_actions:
            found[family] = (np.stack(kept_actions), np.stack(kept_states))
    env.close()
    return found
