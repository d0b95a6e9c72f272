"""The NumPy-only decoder printed in docs/representation.md must agree with `Representation.decode`."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from marskit.representation import load_representation

from .helpers import synthetic_environment, tiny_config, tiny_representation

DOCS = Path(__file__).resolve().parents[2] / "docs" / "representation.md"
GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "representation-v1"


def _snippet() -> dict[str, Any]:
    text = DOCS.read_text()
    code = re.search(r"<!-- numpy-decoder -->\n```python\n(.*?)```", text, re.S)
    assert code is not None, "the numpy decoder snippet is missing from docs/representation.md"
    namespace: dict[str, Any] = {}
    exec(compile(code.group(1), str(DOCS), "exec"), namespace)
    return namespace


def _compare(folder: Path, obs_dim: int, latent_dim: int) -> None:
    snippet = _snippet()
    config, tensors = snippet["load_decoder"](folder)
    rep = load_representation(folder)
    rng = np.random.default_rng(0)
    for _ in range(5):
        state = rng.normal(size=obs_dim)
        latent = rng.uniform(-1.2, 1.2, latent_dim + 1)
        expected = rep.decode(state, latent)
        assert np.allclose(snippet["decode"](config, tensors, state, latent), expected, atol=1e-5)


def test_docs_decoder_matches_on_the_golden_artifact() -> None:
    _compare(GOLDEN, obs_dim=11, latent_dim=4)


@pytest.mark.parametrize("overrides", [{"use_scale": False, "action_head": "linear"}, {}])
def test_docs_decoder_matches_other_configs(overrides: dict[str, Any]) -> None:
    rep = tiny_representation(tiny_config(**overrides))
    generator = torch.Generator().manual_seed(1)
    for name in ("state_mean", "state_std", "latent_centre", "latent_half_width"):
        buffer = getattr(rep.model, name)  # non-trivial statistics and bounds
        buffer.add_(torch.rand(buffer.shape, generator=generator) + 0.1)
    artifact = rep.save("docs", config={}, metrics={}, parents=[], environment=synthetic_environment())
    _compare(artifact.path, obs_dim=4, latent_dim=3)
