"""The sc-VAE loss L_MARS (paper Eq. 4 and 7-8), one term at a time.

L = recon + ||zeta_hat - zeta||^2 + kl_weight * KL(q || N(0, I)) + beta * ||delta_hat - delta||

Reductions (per window, then averaged over the batch):
- "sum": recon = sum over the c * act_dim elements of the squared error, zeta term summed over
  act_dim, KL summed over the latent dims, dynamics = the Euclidean norm of the residual error (Eq. 7).
- "mean": every term divided by its element count (recon / (c * act_dim), zeta / act_dim,
  KL / d1) and the dynamics norm divided by sqrt(obs_dim) (the root-mean-square error): the
  per-element form of the paper's reference code, with the same weights.
The residual target delta = s_{t+c} - s_t is standardised with the model's residual statistics.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from marskit.representation.model import Outputs, ScVAE

TERMS = ("reconstruction", "zeta", "kl", "dynamics")


def kl_to_standard_normal(mean: Tensor, log_std: Tensor) -> Tensor:
    """KL(N(mean, std^2) || N(0, I)) per latent dim: 0.5 * (mean^2 + std^2 - 1) - log_std."""
    return 0.5 * (mean.square() + (2 * log_std).exp() - 1.0) - log_std


def transition_scale_torch(actions: Tensor, low: Tensor, high: Tensor) -> tuple[Tensor, Tensor]:
    """eta (B,) and zeta (B, act_dim) of action sequences (B, c, act_dim); as `transition_scale`."""
    c = actions.shape[-2]
    zeta = (actions[..., 1:, :] - actions[..., :-1, :]).abs().sum(dim=-2)
    if c < 2:
        return torch.zeros(actions.shape[:-2], dtype=actions.dtype, device=actions.device), zeta
    eta = (zeta / ((high - low) * (c - 1))).mean(dim=-1)
    return eta, zeta


def loss_terms(
    model: ScVAE,
    out: Outputs,
    actions: Tensor,
    zeta: Tensor,
    residual: Tensor,
    reduction: str,
) -> dict[str, Tensor]:
    """Each unweighted term of L_MARS, averaged over the batch (absent heads give 0)."""
    mean_form = reduction == "mean"
    per_window = (out.actions - actions).square().flatten(1).sum(1)
    terms = {"reconstruction": per_window / (actions[0].numel() if mean_form else 1)}
    kl = kl_to_standard_normal(out.mean, out.log_std).sum(1)
    terms["kl"] = kl / (out.mean.shape[1] if mean_form else 1)
    zero = per_window.new_zeros(())
    if out.zeta is not None:
        err = (out.zeta - zeta).square().sum(1)
        terms["zeta"] = err / (zeta.shape[1] if mean_form else 1)
    if out.residual is not None:
        target = (residual - model.residual_mean) / model.residual_std
        norm = (out.residual - target).square().sum(1).add(1e-12).sqrt()
        terms["dynamics"] = norm / (math.sqrt(residual.shape[1]) if mean_form else 1.0)
    return {name: terms[name].mean() if name in terms else zero for name in TERMS}


def eta_steering(
    model: ScVAE, mean: Tensor, state: Tensor, eta: Tensor, generator: torch.Generator
) -> Tensor:
    """(eta(decode(z, s_t, eta')) - eta')^2 with eta' the batch's eta shuffled: makes a_eta steer.

    Without it the decoder can ignore eta (z already carries it), and a_eta is a dead action
    dimension. The shuffled targets stay inside the data's eta range; z is the posterior mean,
    detached, so only the decoder learns to follow eta.
    """
    order = torch.randperm(len(eta), generator=generator, device=generator.device).to(eta.device)
    target = eta[order]
    decoded = model.action_head(model.trunk(mean.detach(), state, target))
    steered, _ = transition_scale_torch(decoded, model.action_low, model.action_high)
    return (steered - target).square().mean()


def total_loss(terms: dict[str, Tensor], kl_weight: float, beta: float) -> Tensor:
    """L_MARS = recon + zeta + kl_weight * KL + beta * L_dy (paper Eq. 8)."""
    return terms["reconstruction"] + terms["zeta"] + kl_weight * terms["kl"] + beta * terms["dynamics"]
