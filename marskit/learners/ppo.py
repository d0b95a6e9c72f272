"""PPO with the clipped surrogate (Schulman et al. 2017, "Proximal Policy Optimization Algorithms"),
a Gaussian policy with state-independent log std, a separate value network and GAE.

Actions live in [-1, 1]: the policy samples an unbounded Gaussian, the environment receives the
sample clipped to the box, and the log-probabilities are those of the raw sample (as in SB3).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import torch
from torch import nn

from marskit.errors import CompatibilityError, ConfigError
from marskit.learners.networks import GaussianActor, actor_from_tensors, cpu_tensors, mlp
from marskit.learners.offpolicy import adam, check_hidden, check_positive, clone_tree, obs_tensor
from marskit.learners.rollout import RolloutBuffer

HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


@dataclass(frozen=True)
class PPOConfig:
    """PPO hyperparameters; defaults follow the PPO paper's MuJoCo setting and SB3."""

    lr: float = 3e-4  # Adam step size shared by policy and value network
    n_steps: int = 2048  # decisions collected per update (the rollout length)
    n_epochs: int = 10  # passes over the rollout per update
    minibatch_size: int = 64  # transitions per gradient step
    gae_lambda: float = 0.95  # GAE's bias/variance trade-off
    clip_range: float = 0.2  # epsilon of the clipped probability ratio
    ent_coef: float = 0.0  # weight of the entropy bonus
    vf_coef: float = 0.5  # weight of the value loss
    max_grad_norm: float = 0.5  # global gradient norm clip
    log_std_init: float = 0.0  # initial log std of the Gaussian policy
    normalize_advantage: bool = True  # standardise advantages within each minibatch
    hidden: tuple[int, ...] = (256, 256)  # hidden sizes of policy and value nets (MARS Table 2)

    def __post_init__(self) -> None:
        check_positive(self, ("lr", "n_steps", "n_epochs", "minibatch_size", "clip_range"))
        check_positive(self, ("max_grad_norm",))
        check_hidden(self)
        if not 0.0 <= self.gae_lambda <= 1.0:
            raise ConfigError(f"PPOConfig.gae_lambda must be in [0, 1], got {self.gae_lambda}")
        if self.ent_coef < 0 or self.vf_coef < 0:
            raise ConfigError("PPOConfig.ent_coef and vf_coef must be >= 0")


class PPOStep(NamedTuple):
    """One exploratory decision: what to execute and what the rollout must remember."""

    action: np.ndarray  # the sample clipped to [-1, 1], for the environment
    raw_action: np.ndarray  # the unclipped Gaussian sample, for the rollout
    log_prob: np.ndarray  # log pi(raw_action | obs), shape () or (B,)
    value: np.ndarray  # V(obs), shape () or (B,)


def gaussian_log_prob(x: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """log N(x; mean, exp(log_std)^2 I), summed over action dimensions."""
    z = (x - mean) * torch.exp(-log_std)
    return (-0.5 * z.pow(2) - log_std - HALF_LOG_2PI).sum(dim=-1)


class PPO:
    """On-policy learner: collect `n_steps` with `sample`, then `update(rollout, last_value)`."""

    def __init__(
        self, obs_dim: int, act_dim: int, config: PPOConfig, device: torch.device | str, seed: int
    ) -> None:
        device = torch.device(device)  # a string such as 'cpu' is fine too
        self.obs_dim, self.act_dim, self.config, self.device = obs_dim, act_dim, config, device
        init_seed, sample_seed, shuffle_seed = np.random.SeedSequence(seed).generate_state(3)
        gen = torch.Generator().manual_seed(int(init_seed))
        self.actor = GaussianActor(obs_dim, act_dim, config.hidden, gen, config.log_std_init)
        self.actor.to(device)
        self.value_net = mlp([obs_dim, *config.hidden, 1], gen).to(device)
        self._params = [*self.actor.parameters(), *self.value_net.parameters()]
        self.optimizer = adam(self._params, config.lr, device)
        self.sample_generator = torch.Generator(device=device).manual_seed(int(sample_seed))
        # Minibatch order is drawn on the CPU so that it is the same on every device.
        self.shuffle_generator = torch.Generator().manual_seed(int(shuffle_seed))
        self.updates = 0

    def make_rollout(self) -> RolloutBuffer:
        return RolloutBuffer(self.config.n_steps, self.obs_dim, self.act_dim)

    def sample(self, obs: np.ndarray) -> PPOStep:
        """An exploratory action for obs (obs_dim,) or (B, obs_dim), with what the rollout needs."""
        with torch.inference_mode():
            o = obs_tensor(obs, self.obs_dim, self.device)
            mean, log_std = self.actor.mean(o), self.actor.log_std
            eps = torch.randn(mean.shape, generator=self.sample_generator, device=self.device)
            raw = mean + torch.exp(log_std) * eps
            log_prob = gaussian_log_prob(raw, mean, log_std)
            value = self.value_net(o).squeeze(-1)
        raw_np = raw.cpu().numpy()
        return PPOStep(np.clip(raw_np, -1.0, 1.0), raw_np, log_prob.cpu().numpy(), value.cpu().numpy())

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        """An action in [-1, 1]: the clipped mean, or with `explore` a clipped Gaussian sample."""
        if explore:
            return self.sample(obs).action
        with torch.inference_mode():
            return self.actor(obs_tensor(obs, self.obs_dim, self.device)).cpu().numpy()

    def value(self, obs: np.ndarray) -> np.ndarray:
        """V(obs): the bootstrap for `update`'s last_value and for a truncated episode's end."""
        with torch.inference_mode():
            return self.value_net(obs_tensor(obs, self.obs_dim, self.device)).squeeze(-1).cpu().numpy()

    def update(self, rollout: RolloutBuffer, last_value: float) -> dict[str, float]:
        """n_epochs passes of shuffled minibatch steps over the rollout; the rollout is not cleared."""
        cfg = self.config
        n = rollout.size
        if n == 0:
            raise CompatibilityError("PPO.update was given an empty rollout; collect steps first")
        advantage, returns = rollout.advantages(float(last_value), cfg.gae_lambda)
        dev = self.device
        obs = torch.from_numpy(rollout.obs[:n]).to(dev)
        raw_action = torch.from_numpy(rollout.raw_action[:n]).to(dev)
        old_log_prob = torch.from_numpy(rollout.log_prob[:n]).to(dev)
        advantage_t, returns_t = torch.from_numpy(advantage).to(dev), torch.from_numpy(returns).to(dev)
        stats = []
        for _ in range(cfg.n_epochs):
            order = torch.randperm(n, generator=self.shuffle_generator).to(dev)
            for start in range(0, n, cfg.minibatch_size):
                i = order[start : start + cfg.minibatch_size]
                stats.append(self._step(obs[i], raw_action[i], old_log_prob[i], advantage_t[i], returns_t[i]))
        self.updates += 1
        means = torch.stack(stats).mean(dim=0).tolist()
        explained = 1.0 - np.var(returns - rollout.value[:n]) / max(float(np.var(returns)), 1e-8)
        keys = ("losses/policy", "losses/value", "losses/entropy", "charts/approx_kl", "charts/clip_fraction")
        return {**dict(zip(keys, means, strict=True)), "values/explained_variance": float(explained)}

    def _step(
        self,
        obs: torch.Tensor,
        raw_action: torch.Tensor,
        old_log_prob: torch.Tensor,
        advantage: torch.Tensor,
        returns: torch.Tensor,
    ) -> torch.Tensor:
        """One gradient step on L = L^CLIP + vf_coef * L^VF - ent_coef * H (PPO paper, eq. 9)."""
        cfg = self.config
        if cfg.normalize_advantage and len(advantage) > 1:
            advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
        log_std = self.actor.log_std
        ratio = torch.exp(gaussian_log_prob(raw_action, self.actor.mean(obs), log_std) - old_log_prob)
        clipped = ratio.clamp(1.0 - cfg.clip_range, 1.0 + cfg.clip_range)
        policy_loss = -torch.min(ratio * advantage, clipped * advantage).mean()
        value_loss = (self.value_net(obs).squeeze(-1) - returns).pow(2).mean()
        # With a state-independent std the entropy is the same for every state.
        entropy = (0.5 + HALF_LOG_2PI + log_std).sum()
        loss = policy_loss + cfg.vf_coef * value_loss - cfg.ent_coef * entropy
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self._params, cfg.max_grad_norm, foreach=True)
        self.optimizer.step()
        with torch.no_grad():
            log_ratio = torch.log(ratio)
            approx_kl = (ratio - 1.0 - log_ratio).mean()  # the low-variance estimator k3
            clip_fraction = ((ratio - 1.0).abs() > cfg.clip_range).float().mean()
        return torch.stack([policy_loss, value_loss, entropy, approx_kl, clip_fraction]).detach()

    def actor_tensors(self) -> dict[str, torch.Tensor]:
        """Mean network and log std on the CPU; `actor_from_tensors` acts with the clipped mean."""
        return cpu_tensors(self.actor)

    @classmethod
    def actor_from_tensors(
        cls, tensors: Mapping[str, torch.Tensor], device: torch.device | str = "cpu"
    ) -> nn.Module:
        return actor_from_tensors(dict(tensors), device)

    def state(self) -> dict[str, Any]:
        """Networks, optimiser, RNG states and the update counter, for `marskit.core.checkpoint`."""
        return {
            "actor": clone_tree(self.actor.state_dict()),
            "value_net": clone_tree(self.value_net.state_dict()),
            "optimizer": clone_tree(self.optimizer.state_dict()),
            "sample_generator": self.sample_generator.get_state(),
            "shuffle_generator": self.shuffle_generator.get_state(),
            "updates": self.updates,
        }

    def load_state(self, state: Mapping[str, Any]) -> None:
        try:
            self.actor.load_state_dict(state["actor"])
            self.value_net.load_state_dict(state["value_net"])
            self.optimizer.load_state_dict(clone_tree(state["optimizer"]))
        except (KeyError, RuntimeError, ValueError) as exc:
            raise CompatibilityError(f"checkpoint does not fit this PPO: {exc}") from None
        self.sample_generator.set_state(state["sample_generator"].cpu())
        self.shuffle_generator.set_state(state["shuffle_generator"].cpu())
        self.updates = int(state["updates"])
