"""The four ways to act under fragmentary interaction, as environments a generic learner can train in.

- `mars`: latent actions (a_z, a_eta) decoded by a representation into the action sequence;
- `frameskip`: one action, repeated for the whole interval;
- `advance`: the whole c * act_dim sequence as one flat action (advance decision);
- `ideal`: the raw environment, observed every step (the upper reference).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from marskit.envs import (
    AdvanceDecisionEnv,
    FragmentaryInteraction,
    FrameskipEnv,
    LatentActionEnv,
    make_env,
    parse_schedule,
)
from marskit.errors import ConfigError
from marskit.finetune.config import METHODS


def build_env(method: str, env_id: str, schedule: str | None, representation: Any = None) -> gym.Env:
    """The environment a learner sees for `method`; its action space is a Box."""
    if method == "ideal":
        return make_env(env_id)
    if schedule is None:
        raise ConfigError(f"method {method!r} needs a schedule (e.g. constant:8)")
    frag = FragmentaryInteraction(make_env(env_id), parse_schedule(schedule))
    if method == "frameskip":
        return FrameskipEnv(frag)
    if method == "advance":
        return AdvanceDecisionEnv(frag)
    if method == "mars":
        if representation is None:
            raise ConfigError("method 'mars' needs a representation")
        return LatentActionEnv(frag, representation)
    raise ConfigError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")


def to_box(action: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Map a learner's action in [-1, 1] affinely onto the box [low, high]."""
    return (low + (np.asarray(action, dtype=np.float32) + 1.0) * 0.5 * (high - low)).astype(np.float32)
