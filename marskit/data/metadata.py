"""What a collected dataset says about itself beyond its data: who made it, with what, and how to
evaluate on its task (Minari's `author`, `author_email`, `code_permalink`, `requirements`,
`eval_env_spec`).

A lab sets its author fields once, in the environment (`MARSKIT_AUTHOR`, `MARSKIT_AUTHOR_EMAIL`,
`MARSKIT_CODE_PERMALINK`) or in a `--config` file; the command line wins over both.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import os

import gymnasium as gym
from gymnasium.envs.registration import EnvSpec

ENV_DEFAULTS = {
    "author": "MARSKIT_AUTHOR",
    "author_email": "MARSKIT_AUTHOR_EMAIL",
    "code_permalink": "MARSKIT_CODE_PERMALINK",
}
"""Each provenance field and the environment variable that gives its default."""

# The distribution that provides an env, by the module its entry point lives in.
_PROVIDERS = (
    ("gymnasium_robotics", "gymnasium-robotics"),
    ("gymnasium.envs.mujoco", "mujoco"),
)


def provenance_default(field: str) -> str | None:
    """The environment's default for `author`, `author_email` or `code_permalink` (None if unset)."""
    return os.environ.get(ENV_DEFAULTS[field]) or None


def requirements(spec: EnvSpec | None) -> list[str]:
    """pip-style requirements that rebuild the env of `spec`: gymnasium and the env's provider,
    each at least the version that collected the data (Minari warns when an older one is installed)."""
    names = ["gymnasium"]
    entry = spec.entry_point if spec is not None and isinstance(spec.entry_point, str) else ""
    names += [dist for module, dist in _PROVIDERS if entry.startswith(module)]
    return [f"{name}>={importlib.metadata.version(name)}" for name in names]


def eval_env_spec(env: gym.Env, spec: EnvSpec | None) -> EnvSpec | None:
    """The env as evaluation should use it. For the gymnasium-robotics mazes: the task without
    target resets (`continuing_task=False, reset_target=False`: an episode ends at the goal), since
    the waypoint data is collected as one continuing task. Other envs: the collection spec."""
    if spec is None:
        return None
    if hasattr(env.unwrapped, "continuing_task") and hasattr(env.unwrapped, "reset_target"):
        kwargs = {**spec.kwargs, "continuing_task": False, "reset_target": False}
        return dataclasses.replace(spec, kwargs=kwargs)
    return spec
