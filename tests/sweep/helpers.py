"""A tiny sweep: real MuJoCo trials of a few hundred steps, small networks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

TINY_FINETUNE = {
    "learning_starts": 100,
    "eval_every": 200,
    "eval_episodes": 1,
    "checkpoint_every": 200,
    "buffer_size": 2000,
    "learner": {"batch_size": 32, "hidden": [32, 32]},
}
TINY_PRETRAIN = {
    "dataset_steps": 600,
    "steps": 20,
    "hidden": 32,
    "batch_size": 32,
    "eval_interval": 10,
    "checkpoint_interval": 20,
}


def tiny_spec(**changes: Any) -> dict[str, Any]:
    spec = {
        "name": "tiny",
        "envs": ["Hopper-v5"],
        "schedules": ["constant:4"],
        "methods": ["mars", "frameskip"],
        "seeds": [0],
        "steps": 400,
        "pretrain": dict(TINY_PRETRAIN),
        "finetune": dict(TINY_FINETUNE),
    }
    spec.update(changes)
    return spec


def write_toml(path: Path, values: dict[str, Any]) -> Path:
    """Enough TOML for these specs: scalars, lists, and one level of tables (with inline sub-tables)."""

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        return str(v)

    lines = [f"{k} = {value(v)}" for k, v in values.items() if not isinstance(v, dict)]
    for key, table in values.items():
        if isinstance(table, dict):
            lines += ["", f"[{key}]", *(f"{k} = {value(v)}" for k, v in table.items())]
    path.write_text("\n".join(lines) + "\n")
    return path
