"""The update formulas against hand computations: targets with per-transition discounts, target
policy smoothing, delayed actor and soft target updates, GAE, and config validation."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marskit.core.config import config_from_dict
from marskit.errors import ConfigError
from marskit.learners import DDPG, TD3, DDPGConfig, PPOConfig, TD3Config, gae
from marskit.learners.networks import Critic

from .helpers import CPU

HIDDEN = (8, 8)


def set_critic(critic: Critic, first: np.ndarray, last: np.ndarray, bias: np.ndarray) -> None:
    """Per member j: layer 0 = `first[j]` (in, 8), layer 1 = identity, layer 2 = `last[j]` (8,),
    final bias `bias[j]`; with ReLU and non-negative hidden units the critic is linear."""
    with torch.no_grad():
        for weight, b in zip(critic.weights, critic.biases, strict=True):
            weight.zero_()
            b.zero_()
        critic.weights[0].copy_(torch.as_tensor(first, dtype=torch.float32))
        critic.weights[1].copy_(torch.eye(8).expand(critic.members, 8, 8))
        critic.weights[2][:, :, 0] = torch.as_tensor(last, dtype=torch.float32)
        critic.biases[2][:, 0, 0] = torch.as_tensor(bias, dtype=torch.float32)


def read_next_obs(members: int, weights: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """Layer 0 that copies s'_0, s'_1 into hidden units 0, 1 (obs_dim 2, act_dim 1)."""
    first = np.zeros((members, 3, 8))
    first[:, 0, 0] = first[:, 1, 1] = 1.0
    last = np.zeros((members, 8))
    last[:, :2] = weights
    return first, last


BATCH = {
    "obs": torch.zeros(4, 2),
    "action": torch.zeros(4, 1),
    "reward": torch.tensor([1.0, -2.0, 3.0, 0.5]),
    "next_obs": torch.tensor([[0.2, 0.9], [1.5, 0.4], [0.7, 0.1], [0.3, 0.6]]),
    "discount": torch.tensor([0.99, 0.99**3, 0.0, 0.5]),  # gamma, gamma^3 (k = 3), terminal, any
}


def test_td3_target_uses_each_transitions_discount_and_the_min_of_the_twins() -> None:
    td3 = TD3(2, 1, TD3Config(hidden=HIDDEN), CPU, seed=0)
    # Q'_1(s', a) = s'_0 and Q'_2(s', a) = s'_1: the min switches between critics across rows.
    set_critic(td3.target_critic, *read_next_obs(2, [(1.0, 0.0), (0.0, 1.0)]), bias=np.zeros(2))
    set_critic(td3.critic, np.zeros((2, 3, 8)), np.zeros((2, 8)), bias=np.array([0.3, -0.7]))
    next_obs = BATCH["next_obs"].double().numpy()
    y = BATCH["reward"].double().numpy() + BATCH["discount"].double().numpy() * next_obs.min(1)
    metrics = td3.update(BATCH)
    assert metrics["values/target_mean"] == pytest.approx(y.mean(), rel=1e-6)
    expected_loss = np.mean((0.3 - y) ** 2) + np.mean((-0.7 - y) ** 2)
    assert metrics["losses/critic"] == pytest.approx(expected_loss, rel=1e-6)
    assert metrics["values/q_mean"] == pytest.approx(-0.2, rel=1e-6)


def test_ddpg_target_uses_each_transitions_discount() -> None:
    ddpg = DDPG(2, 1, DDPGConfig(hidden=HIDDEN), CPU, seed=0)
    set_critic(ddpg.target_critic, *read_next_obs(1, [(2.0, -1.0)]), bias=np.array([0.1]))
    set_critic(ddpg.critic, np.zeros((1, 3, 8)), np.zeros((1, 8)), bias=np.array([0.4]))
    next_obs = BATCH["next_obs"].double().numpy()
    q_next = 2.0 * next_obs[:, 0] - next_obs[:, 1] + 0.1
    y = BATCH["reward"].double().numpy() + BATCH["discount"].double().numpy() * q_next
    metrics = ddpg.update(BATCH)
    assert metrics["losses/critic"] == pytest.approx(np.mean((0.4 - y) ** 2), rel=1e-6)


def test_td3_target_noise_is_clipped() -> None:
    config = TD3Config(hidden=HIDDEN, policy_noise=10.0, noise_clip=0.3)
    td3 = TD3(2, 1, config, CPU, seed=0)
    # Q'_j(s', a) = relu(a) - relu(-a) = a, and pi'(s') = tanh(0) = 0: the target is the noise.
    first = np.zeros((2, 3, 8))
    first[:, 2, 0], first[:, 2, 1] = 1.0, -1.0
    last = np.zeros((2, 8))
    last[:, 0], last[:, 1] = 1.0, -1.0
    set_critic(td3.target_critic, first, last, bias=np.zeros(2))
    set_critic(td3.critic, np.zeros((2, 3, 8)), np.zeros((2, 8)), bias=np.zeros(2))
    with torch.no_grad():
        td3.target_actor.net[-1].weight.zero_()
        td3.target_actor.net[-1].bias.zero_()
    n = 256
    batch = {
        "obs": torch.zeros(n, 2),
        "action": torch.zeros(n, 1),
        "reward": torch.zeros(n),
        "next_obs": torch.zeros(n, 2),
        "discount": torch.ones(n),
    }
    loss = td3.update(batch)["losses/critic"]  # = 2 mean(noise^2); 0.18 if every draw is clipped
    assert 0.9 * 0.18 < loss <= 0.18 + 1e-6


def test_td3_delays_the_actor_and_soft_updates_the_targets() -> None:
    td3 = TD3(2, 1, TD3Config(hidden=HIDDEN, tau=0.25), CPU, seed=0)
    actor0 = [p.clone() for p in td3.actor.parameters()]
    target0 = [p.clone() for p in td3.target_actor.parameters()]
    critic_target0 = [p.clone() for p in td3.target_critic.parameters()]
    batch = {**BATCH, "obs": torch.randn(4, 2, generator=torch.Generator().manual_seed(0))}
    td3.update(batch)
    assert all(torch.equal(a, b) for a, b in zip(actor0, td3.actor.parameters(), strict=True))
    assert all(torch.equal(a, b) for a, b in zip(target0, td3.target_actor.parameters(), strict=True))
    td3.update(batch)
    assert not all(torch.equal(a, b) for a, b in zip(actor0, td3.actor.parameters(), strict=True))
    pairs = [
        (td3.target_actor.parameters(), target0, td3.actor.parameters()),
        (td3.target_critic.parameters(), critic_target0, td3.critic.parameters()),
    ]
    for targets, before, online in pairs:
        for target, old, new in zip(targets, before, online, strict=True):
            torch.testing.assert_close(target, 0.75 * old + 0.25 * new)


def test_gae_by_hand_with_termination_and_truncation() -> None:
    reward = np.array([1.0, 2.0, 3.0], dtype=np.float32)
    value = np.array([0.5, 0.4, 0.3], dtype=np.float32)
    end = np.array([0.0, 1.0, 0.0], dtype=np.float32)
    final = np.array([0.0, 7.0, 0.0], dtype=np.float32)
    # Row 1 terminates (discount 0); the last row bootstraps from last_value with gamma^2.
    terminated = np.array([0.9, 0.0, 0.81], dtype=np.float32)
    adv, ret = gae(reward, value, terminated, end, final, last_value=2.0, gae_lambda=0.5)
    a2 = 3.0 + 0.81 * 2.0 - 0.3
    a1 = 2.0 - 0.4
    a0 = 1.0 + 0.9 * 0.4 - 0.5 + 0.9 * 0.5 * a1
    np.testing.assert_allclose(adv, [a0, a1, a2], rtol=1e-6)
    np.testing.assert_allclose(ret, adv + value, rtol=1e-6)
    # Row 1 is truncated instead: it bootstraps from its final value, and the trace is still cut.
    truncated = np.array([0.9, 0.9, 0.81], dtype=np.float32)
    adv, _ = gae(reward, value, truncated, end, final, last_value=2.0, gae_lambda=0.5)
    a1 = 2.0 + 0.9 * 7.0 - 0.4
    np.testing.assert_allclose(adv, [1.0 + 0.9 * 0.4 - 0.5 + 0.45 * a1, a1, a2], rtol=1e-6)


@pytest.mark.parametrize(
    ("cls", "values"),
    [
        (TD3Config, {"tau": 0.0}),
        (TD3Config, {"policy_delay": 0}),
        (TD3Config, {"hidden": []}),
        (DDPGConfig, {"critic_lr": -1.0}),
        (PPOConfig, {"gae_lambda": 1.5}),
        (PPOConfig, {"minibatch_size": 0}),
        (TD3Config, {"gamma": 0.99}),  # gamma lives in the stored discounts, not in the learner
    ],
)
def test_bad_config_values_are_config_errors(cls: type, values: dict) -> None:
    with pytest.raises(ConfigError):
        config_from_dict(cls, values)


def test_configs_load_from_toml_style_values() -> None:
    config = config_from_dict(TD3Config, {"hidden": [64, 64], "actor_lr": 1})
    assert config.hidden == (64, 64) and config.actor_lr == 1.0
