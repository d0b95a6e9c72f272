"""gymnasium ids for marskit's environments, registered when marskit is imported.

- `marskit/Fragmentary-v0` (`env_id`, `schedule`): the executor itself; actions are sequences;
- `marskit/Frameskip-v0`, `marskit/AdvanceDecision-v0` (`env_id`, `schedule`): the baselines' envs;
- `marskit/LatentAction-v0` (`representation`, `env_id`, `schedule`): MARS's latent action space.

Every kwarg is a string (a representation *ref*, not the object), so `env.spec.to_json()` works and
`gym.make_vec(..., vectorization_mode="async")` rebuilds each env in its worker from the ref. The
ids default to `fixed_info=True` (fixed-shape infos, which vector envs stack); pass
`fixed_info=False` for the variable-length arrays of `FragmentaryInteraction`. The latent entry point
lives outside `envs/` (it loads a representation), as a string that gymnasium imports only on `make`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import EnvSpec

from marskit.envs.adapters import AdvanceDecisionEnv, FrameskipEnv
from marskit.envs.fragmentary import Exhausted, FragmentaryInteraction, make_fragmentary

NAMESPACE = "marskit"
FRAGMENTARY = "marskit/Fragmentary-v0"
FRAMESKIP = "marskit/Frameskip-v0"
ADVANCE = "marskit/AdvanceDecision-v0"
LATENT = "marskit/LatentAction-v0"
IDS = (FRAGMENTARY, FRAMESKIP, ADVANCE, LATENT)
_LATENT_ENTRY = "marskit.deploy.latent_env:make_latent_action_env"


class RegisteredEnv(gym.Wrapper):
    """The top of an env built from a marskit id: its spec is the id's, not the inner stack's.

    Without it `env.spec` would list the executor and adapter as extra wrappers (with objects in
    their kwargs), and `spec.make()` would wrap them a second time.
    """

    def __init__(self, env: gym.Env, env_id: str) -> None:
        super().__init__(env)
        self._registered_id = env_id

    @property
    def spec(self) -> EnvSpec | None:
        spec = self.env.unwrapped.spec
        if spec is not None and spec.id == self._registered_id:
            return spec
        return super().spec


def make_fragmentary_env(
    env_id: str,
    schedule: str,
    sequence_length: int | None = None,
    exhausted: Exhausted = "hold",
    fixed_info: bool = True,
    **env_kwargs: Any,
) -> gym.Env:
    """Entry point of `marskit/Fragmentary-v0`."""
    frag = make_fragmentary(
        env_id,
        schedule,
        sequence_length=sequence_length,
        exhausted=exhausted,
        fixed_info=fixed_info,
        **env_kwargs,
    )
    return RegisteredEnv(frag, FRAGMENTARY)


def make_frameskip_env(env_id: str, schedule: str, fixed_info: bool = True, **env_kwargs: Any) -> gym.Env:
    """Entry point of `marskit/Frameskip-v0`."""
    frag = make_fragmentary(env_id, schedule, fixed_info=fixed_info, **env_kwargs)
    return RegisteredEnv(FrameskipEnv(frag), FRAMESKIP)


def make_advance_env(env_id: str, schedule: str, fixed_info: bool = True, **env_kwargs: Any) -> gym.Env:
    """Entry point of `marskit/AdvanceDecision-v0`."""
    frag = make_fragmentary(env_id, schedule, fixed_info=fixed_info, **env_kwargs)
    return RegisteredEnv(AdvanceDecisionEnv(frag), ADVANCE)


def registered(frag: FragmentaryInteraction | gym.Env, env_id: str) -> gym.Env:
    """Mark an env built outside this module (the latent entry point) as the id's."""
    return RegisteredEnv(frag, env_id)


def register_envs() -> None:
    """Register the four ids (idempotent: a second import does not warn about re-registration)."""
    entries = {
        FRAGMENTARY: f"{__name__}:make_fragmentary_env",
        FRAMESKIP: f"{__name__}:make_frameskip_env",
        ADVANCE: f"{__name__}:make_advance_env",
        LATENT: _LATENT_ENTRY,
    }
    for env_id, entry_point in entries.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)
