"""Nested training state (weights, optimiser moments, RNG states, counters) on disk without pickle.

Tensors and arrays go to one safetensors file; the rest of the structure goes to JSON beside it,
with `{"__tensor__": key}` / `{"__ndarray__": key}` placeholders. Loading never executes code.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from marskit.core.atomic import replace_dir, staging_dir
from marskit.errors import RunError

TENSORS = "state.safetensors"
STRUCTURE = "state.json"


def save_state(folder: Path, state: dict[str, Any]) -> None:
    """Write `state` into `folder` atomically, replacing an older checkpoint there."""
    tensors: dict[str, torch.Tensor] = {}
    structure = _split(state, tensors, "")
    with staging_dir(folder.parent, prefix=f".{folder.name}-") as tmp:
        save_file(tensors, str(tmp / TENSORS))
        (tmp / STRUCTURE).write_text(json.dumps(structure))
        replace_dir(tmp, folder)


def load_state(folder: Path, device: torch.device | str = "cpu") -> dict[str, Any]:
    """Read a checkpoint written by `save_state`; a missing or damaged one is a `RunError`."""
    try:
        structure = json.loads((folder / STRUCTURE).read_text())
        tensors = load_file(str(folder / TENSORS), device=str(device))
    except (OSError, ValueError, SafetensorError) as exc:
        raise RunError(f"checkpoint {folder} cannot be read ({exc}); start a new run instead") from None
    return _join(structure, tensors)


def _split(value: Any, tensors: dict[str, torch.Tensor], key: str) -> Any:
    if isinstance(value, torch.Tensor):
        tensors[key] = value.detach().to("cpu").contiguous()
        return {"__tensor__": key}
    if isinstance(value, np.ndarray):
        tensors[key] = torch.from_numpy(np.ascontiguousarray(value))
        return {"__ndarray__": key}
    if isinstance(value, dict):
        return {
            "__dict__": [
                [_split(k, tensors, f"{key}.k{i}"), _split(v, tensors, f"{key}.{i}")]
                for i, (k, v) in enumerate(value.items())
            ]
        }
    if isinstance(value, list | tuple):
        items = [_split(v, tensors, f"{key}.{i}") for i, v in enumerate(value)]
        return {"__tuple__": items} if isinstance(value, tuple) else items
    if isinstance(value, np.generic):
        return value.item()
    return value


def _join(value: Any, tensors: dict[str, torch.Tensor]) -> Any:
    if isinstance(value, dict):
        if "__tensor__" in value:
            return tensors[value["__tensor__"]]
        if "__ndarray__" in value:
            return tensors[value["__ndarray__"]].cpu().numpy()
        if "__dict__" in value:
            return {_join(k, tensors): _join(v, tensors) for k, v in value["__dict__"]}
        if "__tuple__" in value:
            return tuple(_join(v, tensors) for v in value["__tuple__"])
    if isinstance(value, list):
        return [_join(v, tensors) for v in value]
    return value
