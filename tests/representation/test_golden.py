"""The committed golden representation must load, verify and decode to its stored values forever."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from marskit.errors import ArtifactError
from marskit.representation import load_representation

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "representation-v1"
EXPECTED = json.loads(GOLDEN.with_name("representation-v1.expected.json").read_text())


def test_golden_decodes_to_the_stored_actions() -> None:
    rep = load_representation(GOLDEN)
    assert (rep.interval, rep.latent_dim, rep.obs_dim, rep.act_dim) == (4, 4, 11, 3)
    case = EXPECTED["decode"]
    states = np.array(case["states"], dtype=np.float32)
    latent = np.array(case["latent_actions"], dtype=np.float32)
    expected = np.array(case["actions"])
    assert np.allclose(rep.decode(states, latent), expected, atol=1e-5)
    single = rep.decode(torch.from_numpy(states[2]), torch.from_numpy(latent[2]))
    assert np.allclose(single.numpy(), expected[2], atol=1e-5)


def test_golden_encodes_to_the_stored_latent_actions() -> None:
    rep = load_representation(GOLDEN)
    case = EXPECTED["encode"]
    latent = rep.encode(
        np.array(case["actions"], dtype=np.float32), np.array(case["states"], dtype=np.float32)
    )
    assert np.allclose(latent, np.array(case["latent_actions"]), atol=1e-5)


@pytest.mark.parametrize("file", ["model.safetensors", "config.json", "manifest.json"])
def test_a_flipped_byte_is_refused(tmp_path: Path, file: str) -> None:
    copy = tmp_path / "golden"
    shutil.copytree(GOLDEN, copy)
    target = copy / file
    data = bytearray(target.read_bytes())
    data[len(data) // 2] ^= 0x01
    target.write_bytes(bytes(data))
    with pytest.raises(ArtifactError):
        load_representation(copy)
