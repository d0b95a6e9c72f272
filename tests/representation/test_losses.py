"""Each term of L_MARS against a hand computation on a tiny batch."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from marskit.data.windows import transition_scale
from marskit.representation.losses import (
    kl_to_standard_normal,
    loss_terms,
    total_loss,
    transition_scale_torch,
)
from marskit.representation.model import Outputs

from .helpers import tiny_representation


def test_kl_matches_the_closed_form() -> None:
    mean = torch.tensor([[0.5, -1.0]])
    log_std = torch.tensor([[0.0, math.log(2.0)]])
    # KL = 0.5 * (mu^2 + sigma^2 - 1) - log sigma per dim
    expected = [0.5 * 0.25, 0.5 * (1.0 + 4.0 - 1.0) - math.log(2.0)]
    assert kl_to_standard_normal(mean, log_std)[0].tolist() == pytest.approx(expected)


def test_zeta_and_eta_by_hand() -> None:
    actions = np.array([[[0.0, 1.0], [0.5, -1.0], [1.0, -1.0]]], dtype=np.float32)
    # zeta_d = sum |a_{i+1} - a_i|: d0 0.5 + 0.5 = 1, d1 2 + 0 = 2; eta = mean(zeta / (2 * B=2))
    low, high = -np.ones(2), np.ones(2)
    eta, zeta = transition_scale_torch(torch.from_numpy(actions), torch.tensor(low), torch.tensor(high))
    assert zeta[0].tolist() == pytest.approx([1.0, 2.0])
    assert eta.item() == pytest.approx((1.0 / 4 + 2.0 / 4) / 2)
    eta_np, zeta_np = transition_scale(actions, low, high)
    assert np.allclose(eta_np, eta.numpy()) and np.allclose(zeta_np, zeta.numpy())


def _hand_batch() -> tuple[Outputs, torch.Tensor, torch.Tensor, torch.Tensor]:
    out = Outputs(
        mean=torch.tensor([[1.0, 0.0, 0.0]]),
        log_std=torch.zeros(1, 3),
        actions=torch.zeros(1, 4, 2),
        zeta=torch.tensor([[1.0, 1.0]]),
        residual=torch.tensor([[3.0, 0.0, 0.0, 4.0]]),
    )
    actions = torch.zeros(1, 4, 2)
    actions[0, 0, 0] = 2.0  # squared error 4 in one of 8 elements
    zeta = torch.tensor([[0.0, 3.0]])  # squared errors 1 and 4
    residual = torch.zeros(1, 4)  # error (3, 0, 0, 4): norm 5
    return out, actions, zeta, residual


def test_summed_terms_by_hand() -> None:
    model = tiny_representation().model
    out, actions, zeta, residual = _hand_batch()
    terms = loss_terms(model, out, actions, zeta, residual, "sum")
    assert terms["reconstruction"].item() == pytest.approx(4.0)
    assert terms["zeta"].item() == pytest.approx(5.0)
    assert terms["kl"].item() == pytest.approx(0.5)  # 0.5 * mu^2 with mu = 1, std = 1
    assert terms["dynamics"].item() == pytest.approx(5.0)  # Euclidean norm, not squared
    assert total_loss(terms, 0.05, 5.0).item() == pytest.approx(4 + 5 + 0.05 * 0.5 + 25)


def test_mean_terms_divide_by_the_element_counts() -> None:
    model = tiny_representation().model
    out, actions, zeta, residual = _hand_batch()
    terms = loss_terms(model, out, actions, zeta, residual, "mean")
    assert terms["reconstruction"].item() == pytest.approx(4.0 / 8)
    assert terms["zeta"].item() == pytest.approx(5.0 / 2)
    assert terms["kl"].item() == pytest.approx(0.5 / 3)
    assert terms["dynamics"].item() == pytest.approx(5.0 / 2)  # norm / sqrt(obs_dim = 4)


def test_residual_target_is_standardised_with_the_model_statistics() -> None:
    model = tiny_representation().model
    model.residual_mean.fill_(1.0)
    model.residual_std.fill_(2.0)
    out, actions, zeta, _ = _hand_batch()
    raw = torch.tensor([[7.0, 1.0, 1.0, 9.0]])  # standardised: (3, 0, 0, 4) -> error 0
    terms = loss_terms(model, out, actions, zeta, raw, "sum")
    assert terms["dynamics"].item() == pytest.approx(0.0, abs=1e-5)


def test_absent_heads_contribute_zero() -> None:
    model = tiny_representation().model
    out, actions, zeta, residual = _hand_batch()
    plain = Outputs(out.mean, out.log_std, out.actions, None, None)
    terms = loss_terms(model, plain, actions, zeta, residual, "sum")
    assert terms["zeta"].item() == 0.0 and terms["dynamics"].item() == 0.0
