"""The two ways a learner learns from a stream of decisions: off-policy replay and on-policy rollouts."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch

from marskit.learners.ppo import PPOStep
from marskit.learners.protocol import Learner, Transition
from marskit.learners.replay import ReplayBuffer, off_policy_fields
from marskit.learners.rollout import RolloutBuffer


@dataclass(frozen=True)
class DriverSettings:
    """How a learner is fed during finetuning (the replay settings matter to off-policy learners only)."""

    obs_dim: int
    act_dim: int
    learning_starts: int  # environment steps of uniformly random actions before learning
    buffer_size: int  # decisions kept in the replay buffer
    updates_per_decision: int  # minibatch updates after each decision
    replay_seed: int  # minibatch sampling
    warmup_seed: int  # the random actions before learning starts


class OffPolicyLearner(Learner, Protocol):
    device: torch.device

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]: ...


class OnPolicyLearner(Learner, Protocol):
    def make_rollout(self) -> RolloutBuffer: ...

    def sample(self, obs: np.ndarray) -> PPOStep: ...

    def value(self, obs: np.ndarray) -> np.ndarray: ...

    def update(self, rollout: RolloutBuffer, last_value: float) -> dict[str, float]: ...


class OffPolicyDriver:
    """Uniform random actions until `learning_starts`, then exploration and minibatch updates."""

    def __init__(self, learner: OffPolicyLearner, batch_size: int, settings: DriverSettings) -> None:
        self.learner = learner
        self.batch_size = batch_size
        self.settings = settings
        fields = off_policy_fields(settings.obs_dim, settings.act_dim)
        self.buffer = ReplayBuffer(settings.buffer_size, fields, seed=settings.replay_seed)
        self.rng = np.random.default_rng(settings.warmup_seed)

    def act(self, obs: np.ndarray, env_steps: int) -> np.ndarray:
        if env_steps < self.settings.learning_starts:
            return self.rng.uniform(-1.0, 1.0, self.settings.act_dim).astype(np.float32)
        return self.learner.act(obs, explore=True)

    def observe(self, transition: Transition, env_steps: int) -> dict[str, float] | None:
        """`env_steps` is the count at the decision, as given to `act`."""
        t = transition
        self.buffer.add(obs=t.obs, action=t.action, reward=t.reward, next_obs=t.next_obs, discount=t.discount)
        if env_steps < self.settings.learning_starts:
            return None
        metrics = None
        for _ in range(self.settings.updates_per_decision):
            metrics = self.learner.update(self.buffer.sample(self.batch_size, self.learner.device))
        return metrics

    def state(self) -> dict[str, Any]:
        return {
            "learner": self.learner.state(),
            "buffer": self.buffer.state(),
            "rng": self.rng.bit_generator.state,
        }

    def load_state(self, state: Mapping[str, Any]) -> None:
        self.learner.load_state(state["learner"])
        self.buffer.load_state(state["buffer"])
        self.rng.bit_generator.state = state["rng"]


class OnPolicyDriver:
    """Sampled actions into a rollout; an update each time it is full. A truncated episode bootstraps
    from V(last state), a terminated one from 0."""

    def __init__(self, learner: OnPolicyLearner) -> None:
        self.learner = learner
        self.rollout = learner.make_rollout()
        self._pending: PPOStep | None = None

    def act(self, obs: np.ndarray, env_steps: int) -> np.ndarray:
        self._pending = self.learner.sample(obs)
        return self._pending.action

    def observe(self, transition: Transition, env_steps: int) -> dict[str, float] | None:
        step, t = self._pending, transition
        if step is None:
            raise RuntimeError("observe() needs the step of a preceding act()")
        done = t.terminated or t.truncated
        final = float(self.learner.value(t.next_obs)) if t.truncated and not t.terminated else 0.0
        self.rollout.add(t.obs, step.raw_action, step.log_prob, step.value, t.reward, t.discount, done, final)
        self._pending = None
        if not self.rollout.full:
            return None
        last_value = 0.0 if done else float(self.learner.value(t.next_obs))
        metrics = self.learner.update(self.rollout, last_value)
        self.rollout.clear()
        return metrics

    def state(self) -> dict[str, Any]:
        return {"learner": self.learner.state(), "rollout": dict(vars(self.rollout))}

    def load_state(self, state: Mapping[str, Any]) -> None:
        self.learner.load_state(state["learner"])
        for key, value in state["rollout"].items():
            setattr(self.rollout, key, value)
