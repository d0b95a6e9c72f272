"""`Representation`: encode/decode shapes and types, bounds mapping, save -> load, refusals."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marskit.errors import ArtifactError, CompatibilityError
from marskit.representation import Representation, load_representation

from .helpers import PARENT, synthetic_environment, tiny_representation


@pytest.fixture
def rep() -> Representation:
    rep = tiny_representation()
    rep.set_bounds(torch.tensor([0.1, -0.2, 0.3]), torch.tensor([0.5, 1.0, 2.0]))
    return rep


def test_decode_shapes_and_types(rep: Representation) -> None:
    rng = np.random.default_rng(0)
    state, latent = rng.normal(size=4), rng.uniform(-1, 1, 4)
    single = rep.decode(state, latent)
    assert isinstance(single, np.ndarray) and single.shape == (4, 2) and single.dtype == np.float32
    batch = rep.decode(rng.normal(size=(6, 4)), rng.uniform(-1, 1, (6, 4)))
    assert isinstance(batch, np.ndarray) and batch.shape == (6, 4, 2)
    as_torch = rep.decode(torch.tensor(state), torch.tensor(latent))
    assert isinstance(as_torch, torch.Tensor) and as_torch.shape == (4, 2)
    assert np.allclose(as_torch.numpy(), single)
    assert np.all(np.abs(batch) <= 1.0)


def test_decode_maps_through_the_latent_bounds(rep: Representation) -> None:
    state = torch.randn(3, 4)
    latent = torch.tensor([[1.0, -1.0, 0.0, 0.2]] * 3)
    z = torch.tensor([[0.6, -1.2, 0.3]] * 3)  # centre + a_z * half_width
    expected = rep.model.decode(z, state, torch.full((3,), 0.6))  # eta = (0.2 + 1) / 2
    assert torch.allclose(rep.decode(state, latent), expected)
    outside = torch.tensor([[3.0, -3.0, 0.0, 5.0]] * 3)  # clamped into [-1, 1] first
    assert torch.allclose(rep.decode(state, outside), rep.decode(state, outside.clamp(-1, 1)))


def test_encode_gives_latent_actions_in_the_box(rep: Representation) -> None:
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (7, 4, 2)).astype(np.float32)
    states = rng.normal(size=(7, 5, 4))
    latent = rep.encode(actions, states)
    assert latent.shape == (7, 4) and np.all(np.abs(latent) <= 1.0)
    eta = np.abs(np.diff(actions, axis=1)).sum(1).mean(1) / (3 * 2)
    assert np.allclose(latent[:, -1], 2 * eta - 1, atol=1e-6)
    single = rep.encode(torch.from_numpy(actions[0]), torch.from_numpy(states[0]))
    assert isinstance(single, torch.Tensor) and single.shape == (4,)
    assert np.allclose(single.numpy(), latent[0], atol=1e-6)


def test_wrong_sizes_are_refused(rep: Representation) -> None:
    with pytest.raises(CompatibilityError, match="obs_dim"):
        rep.check_compatible(obs_dim=11, act_dim=2)
    with pytest.raises(CompatibilityError, match="c_max"):
        rep.check_compatible(obs_dim=4, act_dim=2, interval=8)
    with pytest.raises(CompatibilityError):
        rep.decode(np.zeros(5), np.zeros(4))
    with pytest.raises(CompatibilityError):
        rep.encode(np.zeros((2, 3, 2)), np.zeros((2, 5, 4)))


def test_save_load_decodes_identically(rep: Representation) -> None:
    artifact = rep.save(
        "tiny", config={"note": "test"}, metrics={}, parents=[PARENT], environment=synthetic_environment()
    )
    assert artifact.ref == "tiny:v1" and artifact.kind == "representation"
    loaded = load_representation("tiny:v1")
    state, latent = torch.randn(9, 4), torch.rand(9, 4) * 2 - 1
    assert torch.equal(loaded.decode(state, latent), rep.decode(state, latent))
    assert load_representation(artifact.path).model_config() == rep.model_config()
    assert loaded.artifact is not None and loaded.artifact.ref == "tiny:v1"


def test_from_tensors_round_trip_and_refusal(rep: Representation) -> None:
    copy = Representation.from_tensors(rep.model_config(), rep.tensors())
    state, latent = torch.randn(2, 4), torch.zeros(2, 4)
    assert torch.equal(copy.decode(state, latent), rep.decode(state, latent))
    tensors = rep.tensors()
    tensors.pop("latent_centre")
    with pytest.raises(ArtifactError):
        Representation.from_tensors(rep.model_config(), tensors)
    with pytest.raises(ArtifactError):
        Representation.from_tensors({**rep.model_config(), "format": "other"}, rep.tensors())


def test_tampered_weights_are_detected(rep: Representation) -> None:
    artifact = rep.save("tiny", config={}, metrics={}, parents=[], environment=synthetic_environment())
    weights = artifact.path / "model.safetensors"
    data = bytearray(weights.read_bytes())
    data[-1] ^= 0x01
    weights.chmod(0o644)
    weights.write_bytes(bytes(data))
    with pytest.raises(ArtifactError, match="sha256"):
        load_representation("tiny")
