"""Names of what a sweep makes: datasets, representations and trials, each a pure function of its settings.

A name that says what made the thing is how a rerun finds it again (and skips it), and how two
sweeps with the same settings share one dataset and one representation.
"""

from __future__ import annotations

import hashlib
import json
import re
from typing import Any

DEFAULT_DATASET_STEPS = 100_000
BUILTIN_POLICIES = ("random", "waypoint")


def env_name(env_id: str) -> str:
    return env_id.split("-")[0].lower()


def data_source(policy: str) -> str:
    """The collection policy as a name part: a policy ref names the data too."""
    return policy.replace(":", "-").replace("/", "-")


def is_policy_ref(policy: str) -> bool:
    """A collection policy that is an artifact (it must travel to the node that collects)."""
    return policy not in BUILTIN_POLICIES and not policy.startswith("colored:")


def _size(steps: int) -> str:
    return f"{steps // 1000}k" if steps % 1000 == 0 else str(steps)


def dataset_id(env_id: str, policy: str, steps: int, seed: int = 0) -> str:
    """hopper/random-100k-v0: the pretraining dataset of one (env, policy, size, seed)."""
    suffix = "" if seed == 0 else f"-s{seed}"
    return f"{env_name(env_id)}/{data_source(policy)}-{_size(steps)}{suffix}-v0"


def representation_name(
    env_id: str,
    interval: int,
    policy: str,
    overrides: dict[str, Any],
    dataset_steps: int = DEFAULT_DATASET_STEPS,
    dataset_seed: int = 0,
) -> str:
    """hopper-c8[-DATA][-KEYVALUE...]: one artifact per pretraining variant, in [A-Za-z0-9._-].

    DATA is left out for the default data (100k random steps, seed 0); `overrides` are the
    RepresentationConfig fields that differ from its defaults.
    """
    data = [data_source(policy)] if policy != "random" else []
    if dataset_steps != DEFAULT_DATASET_STEPS or dataset_seed != 0:
        data = [data_source(policy), _size(dataset_steps)] + ([f"s{dataset_seed}"] if dataset_seed else [])
    # a list value such as [0, 100] becomes 0_100
    parts = [f"{k}{re.sub(r'[^A-Za-z0-9.]+', '_', str(v)).strip('_')}" for k, v in sorted(overrides.items())]
    return "-".join([f"{env_name(env_id)}-c{interval}", *data, *parts])


def trial_name(
    sweep: str, env_id: str, method: str, algo: str, schedule: str | None, seed: int, key: Any
) -> str:
    """SWEEP-hopper-mars-td3-constant_8-s0-HASH: readable, and unique to the trial's whole config."""
    digest = hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:8]
    when = re.sub(r"[^A-Za-z0-9.]+", "_", schedule) if schedule else "every"
    readable = f"{sweep}-{env_name(env_id)}-{method}-{algo}-{when}-s{seed}"[:90]
    return f"{readable}-{digest}"
