"""What TD3 and DDPG share: their networks, acting, soft target updates and checkpoints.

Each algorithm keeps its whole update in its own module so it can be read against its paper;
only the plumbing around the update lives here.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from marskit.errors import CompatibilityError, ConfigError
from marskit.learners.networks import Actor, Critic, actor_from_tensors, cpu_tensors


def adam(params: Iterable[nn.Parameter], lr: float, device: torch.device) -> torch.optim.Adam:
    """Fused Adam: one kernel for all parameters, the cheapest optimiser step on CPU and CUDA."""
    fused = device.type in ("cpu", "cuda")
    return torch.optim.Adam(params, lr=lr, fused=fused or None)


def clone_tree(value: Any) -> Any:
    """A deep copy of nested dicts/lists of tensors, so a saved state never aliases live weights."""
    if isinstance(value, torch.Tensor):
        return value.detach().clone()
    if isinstance(value, dict):
        return {k: clone_tree(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(clone_tree(v) for v in value)
    return copy.deepcopy(value)


def obs_tensor(obs: np.ndarray, obs_dim: int, device: torch.device) -> torch.Tensor:
    """Observations (obs_dim,) or (B, obs_dim) as a float32 tensor; other shapes are refused."""
    array = np.asarray(obs, dtype=np.float32)
    if array.ndim not in (1, 2) or array.shape[-1] != obs_dim:
        raise CompatibilityError(
            f"observation of shape {array.shape} given; this learner takes ({obs_dim},) or (batch, {obs_dim})"
        )
    if not array.flags.writeable:  # torch.from_numpy warns on read-only arrays
        array = array.copy()
    return torch.from_numpy(array).to(device)


def check_positive(config: Any, names: Iterable[str]) -> None:
    for name in names:
        if not getattr(config, name) > 0:
            raise ConfigError(f"{type(config).__name__}.{name} must be positive, got {getattr(config, name)}")


def check_correlation(config: Any) -> None:
    rho = config.exploration_correlation
    if not 0.0 <= rho < 1.0:
        raise ConfigError(f"{type(config).__name__}.exploration_correlation must be in [0, 1), got {rho}")


def check_hidden(config: Any) -> None:
    if not config.hidden or any(int(h) <= 0 for h in config.hidden):
        raise ConfigError(f"{type(config).__name__}.hidden must be positive layer sizes, got {config.hidden}")


class OffPolicyLearner:
    """Actor, `critic_members` critics, their targets, Adam optimisers and seeded noise sources."""

    critic_members: ClassVar[int] = 1

    def __init__(
        self, obs_dim: int, act_dim: int, config: Any, device: torch.device | str, seed: int
    ) -> None:
        device = torch.device(device)  # a string such as 'cpu' is fine too
        self.obs_dim, self.act_dim, self.config, self.device = obs_dim, act_dim, config, device
        init_seed, noise_seed, explore_seed = np.random.SeedSequence(seed).generate_state(3)
        gen = torch.Generator().manual_seed(int(init_seed))
        self.actor = Actor(obs_dim, act_dim, config.hidden, gen).to(device)
        self.critic = Critic(obs_dim, act_dim, config.hidden, self.critic_members, gen).to(device)
        self.target_actor = copy.deepcopy(self.actor).requires_grad_(False)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_optimizer = adam(self.actor.parameters(), config.actor_lr, device)
        self.critic_optimizer = adam(self.critic.parameters(), config.critic_lr, device)
        self.noise_generator = torch.Generator(device=device).manual_seed(int(noise_seed))
        self.explore_rng = np.random.default_rng(int(explore_seed))
        self.updates = 0
        self.last_actor_loss = 0.0
        self.explore_noise: np.ndarray | None = None  # the last correlated exploration noise
        self._actor_params = list(self.actor.parameters())
        self._online = [*self.actor.parameters(), *self.critic.parameters()]
        self._targets = [*self.target_actor.parameters(), *self.target_critic.parameters()]

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        """pi(obs) in [-1, 1]; with `explore`, plus noise of std exploration_noise, clipped to the box.

        With `exploration_correlation` rho > 0 the noise is AR(1) across calls,
        e_t = rho * e_{t-1} + sqrt(1 - rho^2) * N(0, sigma^2), so a perturbation persists for about
        1 / (1 - rho) decisions with the same stationary std.
        """
        with torch.inference_mode():
            action = self.actor(obs_tensor(obs, self.obs_dim, self.device)).cpu().numpy()
        if explore:
            noise = self.explore_rng.normal(0.0, self.config.exploration_noise, size=action.shape)
            rho = self.config.exploration_correlation
            if rho and self.explore_noise is not None and self.explore_noise.shape == noise.shape:
                noise = rho * self.explore_noise + np.sqrt(1.0 - rho**2) * noise
            self.explore_noise = noise if rho else None
            action = np.clip(action + noise, -1.0, 1.0)
        return action.astype(np.float32, copy=False)

    def soft_update(self) -> None:
        """theta' <- tau * theta + (1 - tau) * theta' for every target parameter, in one foreach op."""
        with torch.no_grad():
            torch._foreach_lerp_(self._targets, self._online, self.config.tau)

    def actor_tensors(self) -> dict[str, torch.Tensor]:
        """The actor's weights on the CPU: all another project needs to act deterministically."""
        return cpu_tensors(self.actor)

    @classmethod
    def actor_from_tensors(
        cls, tensors: Mapping[str, torch.Tensor], device: torch.device | str = "cpu"
    ) -> nn.Module:
        """The actor rebuilt from `actor_tensors()`: obs tensor -> deterministic action in [-1, 1]."""
        return actor_from_tensors(dict(tensors), device)

    def state(self) -> dict[str, Any]:
        """Networks, targets, optimisers, RNG states and counters, for `marskit.core.checkpoint`."""
        return {
            "actor": clone_tree(self.actor.state_dict()),
            "critic": clone_tree(self.critic.state_dict()),
            "target_actor": clone_tree(self.target_actor.state_dict()),
            "target_critic": clone_tree(self.target_critic.state_dict()),
            "actor_optimizer": clone_tree(self.actor_optimizer.state_dict()),
            "critic_optimizer": clone_tree(self.critic_optimizer.state_dict()),
            "noise_generator": self.noise_generator.get_state(),
            "explore_rng": copy.deepcopy(self.explore_rng.bit_generator.state),
            "updates": self.updates,
            "last_actor_loss": self.last_actor_loss,
            "explore_noise": None if self.explore_noise is None else self.explore_noise.copy(),
        }

    def load_state(self, state: Mapping[str, Any]) -> None:
        try:
            for name in ("actor", "critic", "target_actor", "target_critic"):
                getattr(self, name).load_state_dict(state[name])
            self.actor_optimizer.load_state_dict(clone_tree(state["actor_optimizer"]))
            self.critic_optimizer.load_state_dict(clone_tree(state["critic_optimizer"]))
        except (KeyError, RuntimeError, ValueError) as exc:
            raise CompatibilityError(
                f"checkpoint does not fit this {type(self).__name__} "
                f"(obs_dim {self.obs_dim}, act_dim {self.act_dim}, hidden {self.config.hidden}): {exc}"
            ) from None
        self.noise_generator.set_state(state["noise_generator"].cpu())
        self.explore_rng.bit_generator.state = copy.deepcopy(state["explore_rng"])
        self.updates = int(state["updates"])
        self.last_actor_loss = float(state["last_actor_loss"])
        noise = state.get("explore_noise")
        self.explore_noise = None if noise is None else np.array(noise, dtype=np.float64)
