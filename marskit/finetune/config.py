"""`FinetuneConfig`: everything that decides a finetune run's result, stored in its run folder and policy."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

from marskit.core.config import config_from_dict, setting
from marskit.errors import ConfigError
from marskit.learners import LEARNERS, learner_spec

Method = Literal["mars", "ideal", "frameskip", "advance"]
METHODS: tuple[str, ...] = ("mars", "ideal", "frameskip", "advance")
RewardForm = Literal["sum", "smdp"]
_AT_LEAST_ONE = (
    "steps",
    "eval_every",
    "eval_episodes",
    "checkpoint_every",
    "log_every",
    "buffer_size",
    "representation_every",
    "updates_per_decision",
)


@dataclass(frozen=True)
class FinetuneConfig:
    """A learner (`algo`, its config in `learner`) trained by `method` under fragmentary interaction."""

    env_id: str = setting("Hopper-v5", "gymnasium id of the environment, e.g. Hopper-v5")
    method: Method = setting("mars", "mars (latent actions) or a baseline: ideal, frameskip, advance")
    algo: str = setting("td3", f"learner: {', '.join(LEARNERS)}")
    schedule: str = setting(
        "constant:8", "interval schedule: constant:C, uniform:C_MAX, bernoulli:P:C_MAX or trace:FILE"
    )
    steps: int = setting(300_000, "environment steps to train for (not decisions)")
    seed: int = setting(0, "run seed: every random stream of the run is derived from it")
    gamma: float = setting(0.99, "discount factor")
    reward_form: RewardForm = setting(
        "sum", "sum: summed rewards, gamma per decision (paper); smdp: gamma^i within, gamma^k across"
    )
    learning_starts: int = setting(10_000, "off-policy learners: environment steps of random actions first")
    buffer_size: int = setting(1_000_000, "off-policy learners: decisions kept in the replay buffer")
    updates_per_decision: int = setting(1, "off-policy learners: minibatch updates after each decision")
    eval_every: int = setting(20_000, "environment steps between evaluations of the deterministic policy")
    eval_episodes: int = setting(5, "episodes per evaluation, on a fresh seeded environment")
    checkpoint_every: int = setting(50_000, "environment steps between checkpoints (taken at an episode end)")
    log_every: int = setting(5_000, "environment steps between rows of train.csv and tensorboard")
    representation_updates: bool = setting(
        False, "keep training the sc-VAE on played windows during finetuning (Algorithm 1)"
    )
    representation_every: int = setting(10_000, "environment steps between representation updates")
    representation_steps: int = setting(200, "sc-VAE gradient steps per representation update")
    learner: Any = setting(
        None, "the learner's config: a [learner] table of the fields of TD3Config, DDPGConfig or PPOConfig"
    )

    def __post_init__(self) -> None:
        spec = learner_spec(self.algo)
        if self.method not in METHODS:
            raise ConfigError(f"method {self.method!r} is unknown; choose one of {', '.join(METHODS)}")
        if self.reward_form not in ("sum", "smdp"):
            raise ConfigError(f"reward_form must be 'sum' or 'smdp', got {self.reward_form!r}")
        for name in _AT_LEAST_ONE:
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.learning_starts < 0 or self.representation_steps < 0:
            raise ConfigError("learning_starts and representation_steps must be >= 0")
        if not 0.0 < self.gamma <= 1.0:
            raise ConfigError(f"gamma must be in (0, 1], got {self.gamma}")
        learner = self.learner
        if learner is None or isinstance(learner, dict):
            learner = config_from_dict(spec.config, learner or {}, source=f"[learner] of algo {self.algo}")
        elif not isinstance(learner, spec.config):
            given, wanted = type(learner).__name__, spec.config.__name__
            raise ConfigError(f"learner is a {given}, but algo {self.algo!r} takes a {wanted}")
        object.__setattr__(self, "learner", learner)

    def replace(self, **changes: Any) -> FinetuneConfig:
        """A copy with `changes`; a new `algo` gets that learner's default config unless one is given."""
        if "algo" in changes and "learner" not in changes:
            changes["learner"] = None
        return dataclasses.replace(self, **changes)
