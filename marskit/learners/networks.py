"""Small MLPs for the learners: a tanh actor, an ensemble critic, a Gaussian actor and a value net.

Every network is initialised from an explicit `torch.Generator` (PyTorch's default `nn.Linear`
scheme, U(-1/sqrt(fan_in), 1/sqrt(fan_in))), never from the global RNG, so that a learner's seed
alone fixes its weights and building one learner never shifts another's random stream.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import torch
from torch import nn

from marskit.errors import CompatibilityError


def _init_linear_(weight: torch.Tensor, bias: torch.Tensor, fan_in: int, gen: torch.Generator) -> None:
    bound = 1.0 / math.sqrt(fan_in)
    with torch.no_grad():
        weight.uniform_(-bound, bound, generator=gen)
        bias.uniform_(-bound, bound, generator=gen)


def mlp(sizes: Sequence[int], gen: torch.Generator) -> nn.Sequential:
    """Linear layers with ReLU between them (none after the last), built on the CPU from `gen`."""
    layers: list[nn.Module] = []
    for i, (n_in, n_out) in enumerate(itertools.pairwise(sizes)):
        # The meta device skips nn.Linear's own init, which would draw from the global RNG.
        linear = nn.Linear(n_in, n_out, device="meta").to_empty(device="cpu")
        _init_linear_(linear.weight, linear.bias, n_in, gen)
        layers.append(linear)
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """Deterministic policy pi(s) in [-1, 1]^act_dim (TD3 and DDPG)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int], gen: torch.Generator) -> None:
        super().__init__()
        self.net = mlp([obs_dim, *hidden, act_dim], gen)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(obs))


class GaussianActor(nn.Module):
    """PPO's policy: N(mean(s), exp(log_std)) with a state-independent log std.

    `forward` is the deterministic action (the mean clipped to the box) so that every learner's
    `actor` maps observations to executable actions the same way.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden: Sequence[int],
        gen: torch.Generator,
        log_std_init: float = 0.0,
    ) -> None:
        super().__init__()
        self.net = mlp([obs_dim, *hidden, act_dim], gen)
        self.log_std = nn.Parameter(torch.full((act_dim,), float(log_std_init)))

    def mean(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs).clamp(-1.0, 1.0)


class Critic(nn.Module):
    """`members` independent Q(s, a) MLPs evaluated in one batched pass.

    The twin critics of TD3 are one module: stacked weights (members, in, out) and `baddbmm`
    halve the number of small kernel launches, which is what dominates on a CPU.
    """

    def __init__(
        self, obs_dim: int, act_dim: int, hidden: Sequence[int], members: int, gen: torch.Generator
    ) -> None:
        super().__init__()
        sizes = [obs_dim + act_dim, *hidden, 1]
        self.members = members
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for n_in, n_out in itertools.pairwise(sizes):
            weight = torch.empty(members, n_in, n_out)
            bias = torch.empty(members, 1, n_out)
            for m in range(members):
                # Transposed draw so that member m matches nn.Linear's (out, in) layout and order.
                w_t = torch.empty(n_out, n_in)
                b = torch.empty(n_out)
                _init_linear_(w_t, b, n_in, gen)
                weight[m] = w_t.T
                bias[m, 0] = b
            self.weights.append(nn.Parameter(weight))
            self.biases.append(nn.Parameter(bias))

    def forward(self, obs: torch.Tensor, action: torch.Tensor, members: int | None = None) -> torch.Tensor:
        """Q values of the first `members` critics (all by default), shape (members, batch)."""
        m = self.members if members is None else members
        x = torch.cat([obs, action], dim=-1).expand(m, -1, -1)
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.baddbmm(bias[:m], x, weight[:m])
            if i < last:
                x = torch.relu(x)
        return x.squeeze(-1)


def cpu_tensors(module: nn.Module) -> dict[str, torch.Tensor]:
    """A module's weights as detached CPU copies: what an artifact stores of an actor."""
    return {k: v.detach().cpu().clone() for k, v in module.state_dict().items()}


def actor_from_tensors(tensors: dict[str, torch.Tensor], device: torch.device | str = "cpu") -> nn.Module:
    """Rebuild an `Actor` or `GaussianActor` from its state dict; sizes are read from the shapes.

    This is what lets another project act with a stored policy without the learner or its config.
    """
    weights = sorted(
        (k for k in tensors if k.startswith("net.") and k.endswith(".weight")),
        key=lambda k: int(k.split(".")[1]),
    )
    if not weights:
        raise CompatibilityError(
            f"actor tensors hold no 'net.<i>.weight' entries (got {sorted(tensors)}); "
            "pass the dict that a learner's actor_tensors() returned"
        )
    shapes = [tuple(tensors[k].shape) for k in weights]
    obs_dim, act_dim = shapes[0][1], shapes[-1][0]
    hidden = [s[0] for s in shapes[:-1]]
    gen = torch.Generator().manual_seed(0)  # overwritten by the stored tensors below
    actor: nn.Module
    if "log_std" in tensors:
        actor = GaussianActor(obs_dim, act_dim, hidden, gen)
    else:
        actor = Actor(obs_dim, act_dim, hidden, gen)
    try:
        actor.load_state_dict({k: v.detach().cpu() for k, v in tensors.items()})
    except RuntimeError as exc:
        raise CompatibilityError(f"actor tensors do not form an MLP actor: {exc}") from None
    return actor.to(device).eval()
