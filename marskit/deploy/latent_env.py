"""The entry point of `marskit/LatentAction-v0`: loads the representation from its ref, lazily.

It lives outside `marskit.envs` because it needs `marskit.representation`; gymnasium imports it
only when the id is made, so importing marskit's envs never loads a representation.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from marskit.envs import LatentActionEnv, make_fragmentary
from marskit.envs.fragmentary import Exhausted
from marskit.envs.registration import LATENT, registered
from marskit.representation import load_representation


def make_latent_action_env(
    representation: str,
    env_id: str,
    schedule: str,
    exhausted: Exhausted = "hold",
    fixed_info: bool = True,
    device: str = "cpu",
    **env_kwargs: Any,
) -> gym.Env:
    """`LatentActionEnv` over `env_id` under `schedule`, decoding through the representation `ref`."""
    rep = load_representation(str(representation), device=device)
    frag = make_fragmentary(env_id, schedule, exhausted=exhausted, fixed_info=fixed_info, **env_kwargs)
    return registered(LatentActionEnv(frag, rep), LATENT)
