"""Generic learners over a Box action space normalised to [-1, 1]: TD3, DDPG, PPO and their memories.

They know nothing of representations or fragmentary interaction (`protocol.py` says what the finetune
stage needs of them, `registry.py` lists them): the caller maps [-1, 1] to the
environment (or latent) bounds and stores per-transition discounts (gamma, gamma^k, or 0).
"""

from marskit.learners.ddpg import DDPG, DDPGConfig
from marskit.learners.drivers import DriverSettings, OffPolicyDriver, OnPolicyDriver
from marskit.learners.networks import Actor, Critic, GaussianActor, actor_from_tensors
from marskit.learners.ppo import PPO, PPOConfig, PPOStep
from marskit.learners.protocol import Driver, Learner, Transition
from marskit.learners.registry import LEARNERS, LearnerSpec, learner_spec
from marskit.learners.replay import OFF_POLICY_FIELDS, ReplayBuffer, off_policy_fields
from marskit.learners.rollout import RolloutBuffer, gae
from marskit.learners.td3 import TD3, TD3Config

__all__ = [
    "DDPG",
    "LEARNERS",
    "OFF_POLICY_FIELDS",
    "PPO",
    "TD3",
    "Actor",
    "Critic",
    "DDPGConfig",
    "Driver",
    "DriverSettings",
    "GaussianActor",
    "Learner",
    "LearnerSpec",
    "OffPolicyDriver",
    "OnPolicyDriver",
    "PPOConfig",
    "PPOStep",
    "ReplayBuffer",
    "RolloutBuffer",
    "TD3Config",
    "Transition",
    "actor_from_tensors",
    "gae",
    "learner_spec",
    "off_policy_fields",
]
