"""What the finetune stage needs of a learner, and the memory that feeds it.

A learner maps observations to actions in [-1, 1] and learns from what a `Driver` gives it. The two
drivers (off-policy: a replay buffer and minibatch updates; on-policy: a rollout and an update when it
is full) are the only code that knows how a family of learners learns, so the finetune loop itself
never asks which learner it runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch
from torch import nn


class Learner(Protocol):
    """Acting, checkpointing and exporting: what every learner offers."""

    actor: nn.Module  # obs tensor -> deterministic action in [-1, 1]

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray: ...

    def state(self) -> dict[str, Any]: ...

    def load_state(self, state: Mapping[str, Any]) -> None: ...

    def actor_tensors(self) -> dict[str, torch.Tensor]: ...


@dataclass(frozen=True)
class Transition:
    """One decision as the learner sees it; `discount` multiplies the next value (0 at termination)."""

    obs: np.ndarray
    action: np.ndarray  # in [-1, 1], as returned by `Driver.act`
    reward: float
    discount: float
    next_obs: np.ndarray
    terminated: bool
    truncated: bool


class Driver(Protocol):
    """A learner with its memory: chooses exploratory actions, stores transitions, decides when to learn."""

    learner: Learner

    def act(self, obs: np.ndarray, env_steps: int) -> np.ndarray:
        """The exploratory action in [-1, 1] to execute after `env_steps` environment steps."""
        ...

    def observe(self, transition: Transition, env_steps: int) -> dict[str, float] | None:
        """Store the transition and learn if it is time; the update's metrics, or None."""
        ...

    def state(self) -> dict[str, Any]: ...

    def load_state(self, state: Mapping[str, Any]) -> None: ...
