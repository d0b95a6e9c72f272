"""The network of Table 3: shapes, the log-std clamp, the bounded action head, decoder inputs."""

from __future__ import annotations

import torch

from .helpers import tiny_config, tiny_representation


def _inputs(batch: int = 5, c: int = 4) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    actions = torch.rand(batch, c, 2, generator=g) * 2 - 1
    states = torch.randn(batch, c + 1, 4, generator=g)
    return actions, states, torch.rand(batch, generator=g)


def test_forward_shapes() -> None:
    model = tiny_representation().model
    actions, states, eta = _inputs()
    out = model(actions, states, eta, torch.zeros(5, 3))
    assert out.mean.shape == out.log_std.shape == (5, 3)
    assert out.actions.shape == (5, 4, 2)
    assert out.zeta is not None and out.zeta.shape == (5, 2)
    assert out.residual is not None and out.residual.shape == (5, 4)


def test_log_std_is_clamped() -> None:
    model = tiny_representation().model
    with torch.no_grad():
        model.enc_log_std.bias.fill_(100.0)
    actions, states, eta = _inputs()
    assert model.encode(actions, states, eta)[1].max().item() == 15.0
    with torch.no_grad():
        model.enc_log_std.bias.fill_(-100.0)
    assert model.encode(actions, states, eta)[1].min().item() == -4.0


def test_tanh_head_stays_inside_the_action_bounds() -> None:
    model = tiny_representation().model
    model.action_low.copy_(torch.tensor([-0.5, 0.0]))
    model.action_high.copy_(torch.tensor([0.5, 2.0]))
    with torch.no_grad():
        model.dec_actions.bias.fill_(50.0)
    actions, states, eta = _inputs()
    out = model(actions, states, eta, None).actions
    assert torch.all(out <= model.action_high) and torch.all(out >= model.action_low)


def test_decoder_sees_only_the_first_state() -> None:
    model = tiny_representation().model
    _, states, eta = _inputs()
    z = torch.randn(5, 3)
    changed = states.clone()
    changed[:, 1:] += 10.0
    assert torch.equal(model.decode(z, states[:, 0], eta), model.decode(z, changed[:, 0], eta))


def test_ablations_drop_their_heads_and_the_eta_input() -> None:
    model = tiny_representation(tiny_config(use_scale=False, use_dynamics=False)).model
    assert model.dec_zeta is None and model.dyn_hidden is None
    assert model.dec_condition.in_features == 4  # s_t only, no eta
    actions, states, eta = _inputs()
    out = model(actions, states, eta, None)
    assert out.zeta is None and out.residual is None
    assert torch.equal(out.actions, model(actions, states, 1 - eta, None).actions)
