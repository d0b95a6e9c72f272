"""Each learner must solve the move-to-target task in a few hundred updates.

On the fixed evaluation episodes a uniform random policy scores about -9.7 and the greedy oracle
about -1.6; -3.5 needs most of that gap closed, so a learner that stalls or learns the wrong
sign fails. Small networks and larger step sizes keep each run to about a second.
"""

from __future__ import annotations

import pytest

from marskit.learners import DDPG, PPO, TD3, DDPGConfig, PPOConfig, TD3Config

from .helpers import CPU, evaluate, random_return, train_off_policy, train_ppo

SOLVED = -3.5


def test_random_policy_is_far_from_solved() -> None:
    assert random_return() < SOLVED - 5.0


@pytest.mark.parametrize(
    ("cls", "config"),
    [
        (TD3, TD3Config(actor_lr=1e-3, critic_lr=1e-3, hidden=(64, 64))),
        (DDPG, DDPGConfig(actor_lr=1e-3, critic_lr=1e-3, hidden=(64, 64))),
    ],
    ids=["td3", "ddpg"],
)
def test_off_policy_learner_solves_move_to_target(cls: type, config: object) -> None:
    learner = cls(4, 2, config, CPU, seed=0)
    train_off_policy(learner, steps=1000, warmup=200, batch_size=64, seed=0)  # 800 updates
    assert evaluate(lambda obs: learner.act(obs)) > SOLVED


def test_ppo_solves_move_to_target() -> None:
    config = PPOConfig(lr=1e-3, n_steps=256, n_epochs=10, minibatch_size=64, hidden=(64, 64))
    learner = PPO(4, 2, config, CPU, seed=0)
    train_ppo(learner, updates=12, seed=0)  # 12 rollouts, 480 gradient steps
    assert evaluate(lambda obs: learner.act(obs)) > SOLVED
