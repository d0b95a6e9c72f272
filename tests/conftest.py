"""Every test writes under its own temporary folder; nothing touches ~/.marskit or ~/.minari."""

from __future__ import annotations

import pytest
import torch

torch.set_num_threads(1)


@pytest.fixture(autouse=True)
def isolated_home(tmp_path, monkeypatch):
    """Point MARSKIT_HOME and Minari's store at a fresh temporary folder for each test."""
    monkeypatch.setenv("MARSKIT_HOME", str(tmp_path / "marskit-home"))
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    return tmp_path
