"""Collection policies: random, colored noise, structured mixes, the PointMaze waypoint controller, artifacts.

Every policy draws its randomness from the np.random.Generator it is given, so a seed fixes the data.
A policy is asked for one action per step; the noise policies generate a whole episode's block at
reset so that a step costs an index, not a sampling call.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any, Protocol

import colorednoise
import gymnasium as gym
import numpy as np

from marskit.data.block import BlockPolicy
from marskit.data.mix import MixPolicy, parse_families
from marskit.errors import CompatibilityError, DatasetError

_DEFAULT_BLOCK = 1000


class CollectionPolicy(Protocol):
    def reset(self, observation: np.ndarray) -> None:
        """Start a new episode from `observation`."""

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The float32 action, inside the bounds, to execute now."""


class RandomPolicy(BlockPolicy):
    """Uniform in the action box."""

    def _generate(self, n: int) -> np.ndarray:
        return self.rng.uniform(self.low, self.high, size=(n, len(self.low)))


class ColoredNoisePolicy(BlockPolicy):
    """Gaussian noise with a 1/f^beta spectrum per action dimension (0 white, 1 pink, 2 red).

    Unit variance in the normalised box (std = half the action range), clipped to the bounds.
    """

    def __init__(self, space: gym.spaces.Box, rng: np.random.Generator, block: int, beta: float):
        super().__init__(space, rng, block)
        self.beta = beta

    def _generate(self, n: int) -> np.ndarray:
        noise = colorednoise.powerlaw_psd_gaussian(self.beta, (len(self.low), n), random_state=self.rng).T
        centre = (self.high + self.low) / 2
        half = (self.high - self.low) / 2
        return centre + half * noise


class SequencePolicy:
    """Plays each (c, act_dim) sequence of a sequence model open-loop, re-planning when it is used up.

    `model` is anything with `.act(obs) -> (c, act_dim)`: a marskit policy artifact, or a stand-in.
    """

    def __init__(self, model: Any, space: gym.spaces.Box) -> None:
        self.model = model
        self.low = space.low.astype(np.float32)
        self.high = space.high.astype(np.float32)
        self._queue: deque[np.ndarray] = deque()

    def reset(self, observation: np.ndarray) -> None:
        self._queue.clear()

    def act(self, observation: np.ndarray) -> np.ndarray:
        if not self._queue:
            sequence = np.asarray(self.model.act(observation), dtype=np.float32)
            if sequence.ndim != 2 or sequence.shape[1] != len(self.low) or len(sequence) == 0:
                raise DatasetError(
                    f"the policy returned actions of shape {sequence.shape}; expected (c, {len(self.low)})"
                )
            self._queue.extend(np.clip(sequence, self.low, self.high))
        return self._queue.popleft()


SequencePolicyLoader = Callable[[str, gym.spaces.Box], CollectionPolicy]
_loaders: list[SequencePolicyLoader] = []


def register_policy_loader(loader: SequencePolicyLoader) -> None:
    """Let `make_policy` resolve specs it does not know (the finetune stage registers policy artifacts),
    so that this layer collects with trained policies without depending on the layers that make them."""
    if loader not in _loaders:
        _loaders.append(loader)


def episode_block(env: gym.Env) -> int:
    """The length of one pre-generated block: the episode limit when the env has one."""
    limit = env.spec.max_episode_steps if env.spec is not None else None
    return int(limit) if limit else _DEFAULT_BLOCK


def parse_beta(spec: str) -> float:
    try:
        return float(spec.split(":", 1)[1])
    except ValueError:
        raise DatasetError(f"policy {spec!r}: use colored:BETA with a number, e.g. colored:1") from None


def check_policy_fits(policy: str, env_id: str) -> None:
    """Refuse a policy that cannot steer the environment, before any environment is made for it."""
    if policy == "waypoint" and not env_id.startswith("PointMaze"):
        raise CompatibilityError(
            f"--policy waypoint steers a PointMaze_* environment (e.g. PointMaze_Medium-v3), not "
            f"{env_id}; collect {env_id} with random or colored:BETA"
        )


def env_kwargs_for(policy: str) -> dict[str, Any]:
    """The env options a policy collects with: the waypoint data is one continuing task, as in D4RL."""
    return {"continuing_task": True, "reset_target": True} if policy == "waypoint" else {}


def make_policy(spec: str, env: gym.Env, rng: np.random.Generator) -> CollectionPolicy:
    """The collection policy named by `spec` (random, colored:BETA, mix[:FAMILIES], waypoint or a ref)."""
    space = env.action_space
    assert isinstance(space, gym.spaces.Box)
    if spec == "random":
        return RandomPolicy(space, rng, episode_block(env))
    if spec.startswith("colored:"):
        return ColoredNoisePolicy(space, rng, episode_block(env), parse_beta(spec))
    if spec == "mix" or spec.startswith("mix:"):
        return MixPolicy(space, rng, episode_block(env), parse_families(spec))
    if spec == "waypoint":
        from marskit.data.waypoint import WaypointPolicy

        return WaypointPolicy(env, rng)
    if not _loaders:
        raise DatasetError(
            f"policy {spec!r} is not random, colored:BETA or waypoint (import marskit for refs)"
        )
    return _loaders[-1](spec, space)
