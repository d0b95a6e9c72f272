"""Configs from TOML, checkpoints without pickle, atomic writes, run logs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import torch

from marskit.core.checkpoint import load_state, save_state
from marskit.core.config import config_to_dict, load_config
from marskit.core.runs import Run
from marskit.errors import ConfigError, RunError


@dataclass(frozen=True)
class Inner:
    width: int = 4


@dataclass(frozen=True)
class Example:
    steps: int = 10
    lr: float = 1e-3
    name: str = "x"
    hidden: tuple[int, ...] = (8, 8)
    inner: Inner = field(default_factory=Inner)


def test_toml_then_overrides(tmp_path: Path) -> None:
    file = tmp_path / "c.toml"
    file.write_text("steps = 5\nlr = 1\nhidden = [3]\n[inner]\nwidth = 7\n")
    config = load_config(Example, file, {"steps": 9, "name": None})
    assert config == Example(steps=9, lr=1.0, hidden=(3,), inner=Inner(7))
    assert config_to_dict(config)["inner"] == {"width": 7}


def test_unknown_key_and_wrong_type_are_clear(tmp_path: Path) -> None:
    file = tmp_path / "c.toml"
    file.write_text("stepz = 5\n")
    with pytest.raises(ConfigError, match=r"unknown key\(s\) stepz; valid keys: hidden, inner, lr"):
        load_config(Example, file)
    with pytest.raises(ConfigError, match="steps: expected int"):
        load_config(Example, None, {"steps": "many"})
    file.write_text("steps = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(Example, file)


def test_checkpoint_round_trip_keeps_types(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    rng.random(5)
    generator = torch.Generator().manual_seed(4)
    state = {
        "net": {"w": torch.randn(2, 3)},
        "optim": {"state": {0: {"step": torch.tensor(3.0)}}, "param_groups": [{"lr": 0.1, "params": [0]}]},
        "rng": rng.bit_generator.state,
        "torch_rng": generator.get_state(),
        "array": np.arange(6, dtype=np.float32).reshape(2, 3),
        "counters": (1, 2),
    }
    save_state(tmp_path / "ckpt", state)
    save_state(tmp_path / "ckpt", state)  # replacing an older checkpoint keeps one folder
    loaded = load_state(tmp_path / "ckpt")
    assert torch.equal(loaded["net"]["w"], state["net"]["w"])
    assert loaded["optim"]["state"][0]["step"].item() == 3.0
    assert loaded["counters"] == (1, 2)
    np.testing.assert_array_equal(loaded["array"], state["array"])
    restored = np.random.default_rng()
    restored.bit_generator.state = loaded["rng"]
    assert restored.random() == rng.random()
    assert torch.equal(torch.Generator().set_state(loaded["torch_rng"]).get_state(), generator.get_state())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt"]


def test_damaged_checkpoint_is_a_run_error(tmp_path: Path) -> None:
    save_state(tmp_path / "ckpt", {"w": torch.zeros(2)})
    (tmp_path / "ckpt" / "state.safetensors").write_bytes(b"junk")
    with pytest.raises(RunError, match="cannot be read"):
        load_state(tmp_path / "ckpt")


def test_run_logs_csv_and_truncates_on_resume() -> None:
    run = Run.create("pretrain", "demo", {"steps": 3})
    for step in (1, 2, 3):
        run.log("train", step, {"loss": 1.0 / step})
    run.close()
    assert [row["step"] for row in run.read_log("train")] == [1, 2, 3]
    run.truncate_logs(2)
    assert [row["loss"] for row in run.read_log("train")] == [1.0, 0.5]
    assert any((run.path / "tensorboard").iterdir())
    with pytest.raises(RunError, match="before its first checkpoint"):
        Run.open(run.id, "pretrain")
    with pytest.raises(RunError, match="not a finetune run"):
        save_state(run.checkpoint, {"x": torch.zeros(1)})
        Run.open(run.id, "finetune")
