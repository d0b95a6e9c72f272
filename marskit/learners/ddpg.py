"""DDPG (Lillicrap et al. 2016, "Continuous control with deep reinforcement learning", Algorithm 1)
over a Box action space normalised to [-1, 1], with the same interface as `TD3`.

As in TD3, the transition's `discount` (gamma, gamma^k, or 0 at termination) replaces gamma.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from marskit.errors import ConfigError
from marskit.learners.offpolicy import OffPolicyLearner, check_correlation, check_hidden, check_positive


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG hyperparameters; defaults are MARS-DDPG's (paper Table 4)."""

    actor_lr: float = 1e-4  # Adam step size of the actor (MARS Table 4)
    critic_lr: float = 3e-4  # Adam step size of the critic (MARS Table 4)
    tau: float = 0.005  # Polyak factor of the target networks (TD3's choice; DDPG paper 0.001)
    exploration_noise: float = 0.1  # std of the Gaussian noise added by act(explore=True)
    exploration_correlation: float = 0.0  # rho of AR(1) exploration noise across decisions (0: i.i.d.)
    batch_size: int = 128  # minibatch size for the caller's sampling (MARS Table 4)
    hidden: tuple[int, ...] = (256, 256)  # hidden layer sizes of actor and critic (MARS Table 2)

    def __post_init__(self) -> None:
        check_correlation(self)
        check_positive(self, ("actor_lr", "critic_lr", "batch_size"))
        check_hidden(self)
        if not 0.0 < self.tau <= 1.0:
            raise ConfigError(f"DDPGConfig.tau must be in (0, 1], got {self.tau}")
        if self.exploration_noise < 0:
            raise ConfigError(f"DDPGConfig.exploration_noise must be >= 0, got {self.exploration_noise}")


class DDPG(OffPolicyLearner):
    """One critic, no target smoothing, actor and targets updated on every step."""

    critic_members = 1

    def __init__(
        self, obs_dim: int, act_dim: int, config: DDPGConfig, device: torch.device | str, seed: int
    ) -> None:
        super().__init__(obs_dim, act_dim, config, device, seed)
        self.config: DDPGConfig = config

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        """One DDPG iteration on a minibatch of `obs, action, reward, next_obs, discount`."""
        obs, action, next_obs = batch["obs"], batch["action"], batch["next_obs"]
        reward, discount = batch["reward"].reshape(-1), batch["discount"].reshape(-1)
        self.updates += 1

        with torch.no_grad():
            # y = r + discount * Q'(s', pi'(s'))
            target = reward + discount * self.target_critic(next_obs, self.target_actor(next_obs))[0]

        q = self.critic(obs, action)[0]
        critic_loss = (q - target).pow(2).mean()
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()

        # Deterministic policy gradient; only the actor's weights receive gradients.
        actor_loss = -self.critic(obs, self.actor(obs))[0].mean()
        self.actor_optimizer.zero_grad(set_to_none=True)
        actor_loss.backward(inputs=self._actor_params)
        self.actor_optimizer.step()
        self.soft_update()

        values = torch.stack(
            [critic_loss.detach(), actor_loss.detach(), q.detach().mean(), target.mean()]
        ).tolist()
        self.last_actor_loss = values[1]
        return {
            "losses/critic": values[0],
            "losses/actor": values[1],
            "values/q_mean": values[2],
            "values/target_mean": values[3],
        }
