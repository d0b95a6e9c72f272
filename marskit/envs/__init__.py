"""Fragmentary interaction: schedules, the executor wrapper, the baseline and latent adapters."""

from marskit.envs.adapters import AdvanceDecisionEnv, Decoder, FrameskipEnv, LatentActionEnv
from marskit.envs.fragmentary import FragmentaryInteraction, make_fragmentary, schedule_seed
from marskit.envs.make import describe_spaces, flatten_observation, make_env
from marskit.envs.registration import register_envs
from marskit.envs.schedules import (
    SCHEDULE_FORMS,
    BernoulliLoss,
    Constant,
    Schedule,
    Trace,
    UniformRandom,
    parse_schedule,
)

__all__ = [
    "SCHEDULE_FORMS",
    "AdvanceDecisionEnv",
    "BernoulliLoss",
    "Constant",
    "Decoder",
    "FragmentaryInteraction",
    "FrameskipEnv",
    "LatentActionEnv",
    "Schedule",
    "Trace",
    "UniformRandom",
    "describe_spaces",
    "flatten_observation",
    "make_env",
    "make_fragmentary",
    "parse_schedule",
    "schedule_seed",
]

register_envs()
