"""The encoder's condition: old configs read as the window of states; "start" reads s_t alone."""

from __future__ import annotations

import numpy as np
import torch

from marskit.representation import ModelConfig, Representation

from .helpers import tiny_config, tiny_representation


def test_a_config_without_the_field_is_the_window_encoder() -> None:
    values = tiny_representation().model_config()
    values.pop("encoder_condition")
    assert ModelConfig.from_dict(values).encoder_condition == "window"


def test_the_start_encoder_ignores_the_future_states() -> None:
    rep = tiny_representation(tiny_config())
    config = ModelConfig.from_dict({**rep.model_config(), "encoder_condition": "start"})
    start = Representation.create(config, -np.ones(2), np.ones(2), seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (6, 4, 2)).astype(np.float32)
    states = rng.normal(size=(6, 5, 4)).astype(np.float32)
    moved = states.copy()
    moved[:, 1:] += 1.0
    assert np.allclose(start.encode(actions, states), start.encode(actions, moved))
    assert not np.allclose(rep.encode(actions, states), rep.encode(actions, moved))
    assert start.model.enc_condition.weight.shape[1] == 4 + 1
    assert isinstance(start.model.enc_condition.weight, torch.Tensor)
