"""TD3 (Fujimoto, van Hoof and Meger 2018, "Addressing Function Approximation Error in Actor-Critic
Methods", Algorithm 1) over a Box action space normalised to [-1, 1].

The learner never sees gamma: each stored transition carries `discount`, the factor of the next
value in the target (gamma, gamma^k for a semi-MDP decision of k steps, 0 at termination).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from marskit.errors import ConfigError
from marskit.learners.offpolicy import OffPolicyLearner, check_correlation, check_hidden, check_positive


@dataclass(frozen=True)
class TD3Config:
    """TD3 hyperparameters; defaults are MARS-TD3's (paper Table 4) and otherwise TD3's own."""

    actor_lr: float = 1e-4  # Adam step size of the actor (MARS Table 4; TD3 paper 1e-3)
    critic_lr: float = 3e-4  # Adam step size of the twin critics (MARS Table 4)
    tau: float = 0.005  # Polyak factor of the target networks
    policy_noise: float = 0.2  # std of the target policy smoothing noise, in action units
    noise_clip: float = 0.5  # the smoothing noise is clipped to [-noise_clip, noise_clip]
    policy_delay: int = 2  # actor and target updates happen every policy_delay critic updates
    exploration_noise: float = 0.1  # std of the Gaussian noise added by act(explore=True)
    exploration_correlation: float = 0.0  # rho of AR(1) exploration noise across decisions (0: i.i.d.)
    batch_size: int = 128  # minibatch size for the caller's sampling (MARS Table 4; sfujim 256)
    hidden: tuple[int, ...] = (256, 256)  # hidden layer sizes of actor and critics (MARS Table 2)

    def __post_init__(self) -> None:
        check_correlation(self)
        check_positive(self, ("actor_lr", "critic_lr", "policy_delay", "batch_size"))
        check_hidden(self)
        if not 0.0 < self.tau <= 1.0:
            raise ConfigError(f"TD3Config.tau must be in (0, 1], got {self.tau}")
        for name in ("policy_noise", "noise_clip", "exploration_noise"):
            if getattr(self, name) < 0:
                raise ConfigError(f"TD3Config.{name} must be >= 0, got {getattr(self, name)}")


class TD3(OffPolicyLearner):
    """Twin critics, target policy smoothing and a delayed actor; `update` is the whole algorithm."""

    critic_members = 2

    def __init__(
        self, obs_dim: int, act_dim: int, config: TD3Config, device: torch.device | str, seed: int
    ) -> None:
        super().__init__(obs_dim, act_dim, config, device, seed)
        self.config: TD3Config = config

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        """One TD3 iteration on a minibatch of `obs, action, reward, next_obs, discount`.

        `losses/actor` is the loss of the latest delayed actor step (0 before the first one), so
        every update returns the same keys.
        """
        cfg = self.config
        obs, action, next_obs = batch["obs"], batch["action"], batch["next_obs"]
        reward, discount = batch["reward"].reshape(-1), batch["discount"].reshape(-1)
        self.updates += 1

        with torch.no_grad():
            # Target policy smoothing: a~ = clip(pi'(s') + clip(eps, -c, c), -1, 1), eps ~ N(0, sigma).
            noise = (
                torch.randn(action.shape, generator=self.noise_generator, device=action.device)
                .mul_(cfg.policy_noise)
                .clamp_(-cfg.noise_clip, cfg.noise_clip)
            )
            next_action = (self.target_actor(next_obs) + noise).clamp_(-1.0, 1.0)
            # Clipped double Q-learning: y = r + discount * min_j Q'_j(s', a~).
            target_q = self.target_critic(next_obs, next_action).min(dim=0).values
            target = reward + discount * target_q

        # Both critics regress on the same target: sum over critics of the mean squared error.
        q = self.critic(obs, action)
        critic_loss = (q - target).pow(2).mean(dim=1).sum()
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()
        logged = [critic_loss.detach(), q.detach().mean(), target.mean()]

        if self.updates % cfg.policy_delay == 0:
            # Deterministic policy gradient through Q_1 only; critic weights get no gradient.
            actor_loss = -self.critic(obs, self.actor(obs), members=1).mean()
            self.actor_optimizer.zero_grad(set_to_none=True)
            actor_loss.backward(inputs=self._actor_params)
            self.actor_optimizer.step()
            self.soft_update()
            logged.append(actor_loss.detach())

        values = torch.stack(logged).tolist()  # one device sync for all metrics
        if len(values) == 4:
            self.last_actor_loss = values[3]
        return {
            "losses/critic": values[0],
            "losses/actor": self.last_actor_loss,
            "values/q_mean": values[1],
            "values/target_mean": values[2],
        }
