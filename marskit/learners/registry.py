"""Every learner the finetune stage can run, by name: its config class and how to build it with its driver.

Adding a learner means writing its module in this package and one entry here; nothing else changes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch

from marskit.errors import ConfigError
from marskit.learners.ddpg import DDPG, DDPGConfig
from marskit.learners.drivers import DriverSettings, OffPolicyDriver, OnPolicyDriver
from marskit.learners.ppo import PPO, PPOConfig
from marskit.learners.protocol import Driver
from marskit.learners.td3 import TD3, TD3Config

DriverFactory = Callable[[Any, torch.device, int, DriverSettings], Driver]
"""(learner config, device, learner seed, settings) -> a driver holding a fresh learner."""


@dataclass(frozen=True)
class LearnerSpec:
    config: type  # the learner's frozen config dataclass
    build: DriverFactory


def _off_policy(cls: type) -> DriverFactory:
    def build(config: Any, device: torch.device, seed: int, settings: DriverSettings) -> Driver:
        learner = cls(settings.obs_dim, settings.act_dim, config, device, seed)
        return OffPolicyDriver(learner, config.batch_size, settings)

    return build


def _on_policy(cls: type) -> DriverFactory:
    def build(config: Any, device: torch.device, seed: int, settings: DriverSettings) -> Driver:
        return OnPolicyDriver(cls(settings.obs_dim, settings.act_dim, config, device, seed))

    return build


LEARNERS: dict[str, LearnerSpec] = {
    "td3": LearnerSpec(TD3Config, _off_policy(TD3)),
    "ddpg": LearnerSpec(DDPGConfig, _off_policy(DDPG)),
    "ppo": LearnerSpec(PPOConfig, _on_policy(PPO)),
}


def learner_spec(algo: str) -> LearnerSpec:
    try:
        return LEARNERS[algo]
    except KeyError:
        raise ConfigError(f"algo {algo!r} is unknown; choose one of {', '.join(LEARNERS)}") from None
