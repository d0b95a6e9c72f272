"""A ring-buffer replay memory over named float32 fields, sampled uniformly from its own generator.

All fields of a row live side by side in one (capacity, width) array, so that a minibatch is one
fancy-indexing gather and one host-to-device copy however many fields there are; `data[name]` is
a writable view of one field (the finetune stage rewrites stored latent actions in place).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from marskit.errors import CompatibilityError, ConfigError

OFF_POLICY_FIELDS = ("obs", "action", "reward", "next_obs", "discount")


def off_policy_fields(obs_dim: int, act_dim: int) -> dict[str, tuple[int, ...]]:
    """The fields TD3 and DDPG read; `discount` multiplies the next value (gamma^k, 0 at the end)."""
    return {
        "obs": (obs_dim,),
        "action": (act_dim,),
        "reward": (),
        "next_obs": (obs_dim,),
        "discount": (),
    }


class ReplayBuffer:
    """Preallocated ring buffer; `add` overwrites the oldest row once `capacity` rows are stored."""

    def __init__(self, capacity: int, fields: Mapping[str, tuple[int, ...]], seed: int) -> None:
        if capacity <= 0:
            raise ConfigError(f"replay capacity must be positive, got {capacity}")
        if not fields:
            raise ConfigError("a replay buffer needs at least one field")
        self.capacity = int(capacity)
        self.fields = {name: tuple(int(d) for d in shape) for name, shape in fields.items()}
        self._slices: dict[str, slice] = {}
        start = 0
        for name, shape in self.fields.items():
            if any(d <= 0 for d in shape):
                raise ConfigError(f"replay field {name!r} has an invalid shape {shape}")
            width = math.prod(shape)
            self._slices[name] = slice(start, start + width)
            start += width
        self._storage = np.zeros((self.capacity, start), dtype=np.float32)
        self.data: dict[str, np.ndarray] = {
            name: self._field_view(self._storage, name) for name in self.fields
        }
        self.rng = np.random.default_rng(seed)
        self.position = 0
        self.size = 0

    def _field_view(self, rows: np.ndarray, name: str) -> np.ndarray:
        view = rows[:, self._slices[name]].reshape(len(rows), *self.fields[name])
        assert np.may_share_memory(view, rows), "field views must alias the storage"
        return view

    def __len__(self) -> int:
        return self.size

    def add(self, **row: Any) -> None:
        """Store one transition; every field must be given."""
        self._check_keys(row)
        for name, value in row.items():
            self.data[name][self.position] = value
        self.position = (self.position + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def add_batch(self, **rows: Any) -> None:
        """Store n transitions at once (arrays with a leading n); only the last `capacity` stay."""
        self._check_keys(rows)
        arrays = {name: np.asarray(value, dtype=np.float32) for name, value in rows.items()}
        lengths = {len(a) for a in arrays.values()}
        if len(lengths) != 1:
            raise CompatibilityError(f"add_batch fields have different lengths {sorted(lengths)}")
        n = lengths.pop()
        keep = min(n, self.capacity)
        index = (self.position + np.arange(n - keep, n)) % self.capacity
        for name, array in arrays.items():
            self.data[name][index] = array[n - keep :]
        self.position = int((self.position + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int, device: torch.device | str) -> dict[str, torch.Tensor]:
        """A uniform minibatch (with replacement) of the stored rows, as float32 tensors on `device`."""
        if self.size == 0:
            raise CompatibilityError("cannot sample from an empty replay buffer; add rows first")
        index = self.rng.integers(0, self.size, size=batch_size)
        rows = torch.from_numpy(self._storage[index]).to(device)
        return {
            name: rows[:, self._slices[name]].reshape(batch_size, *shape)
            for name, shape in self.fields.items()
        }

    def state(self) -> dict[str, Any]:
        """Everything needed to resume exactly: the filled rows, the write position, the RNG."""
        return {
            "capacity": self.capacity,
            "fields": {name: list(shape) for name, shape in self.fields.items()},
            "rows": self._storage[: self.size].copy(),
            "position": self.position,
            "rng": self.rng.bit_generator.state,
        }

    def load_state(self, state: Mapping[str, Any]) -> None:
        fields = {name: tuple(shape) for name, shape in state["fields"].items()}
        if int(state["capacity"]) != self.capacity or fields != self.fields:
            raise CompatibilityError(
                f"replay checkpoint holds capacity {state['capacity']} and fields {fields}, "
                f"but this buffer has capacity {self.capacity} and fields {self.fields}"
            )
        rows = np.asarray(state["rows"], dtype=np.float32)
        self._storage[: len(rows)] = rows
        self._storage[len(rows) :] = 0.0
        self.size = len(rows)
        self.position = int(state["position"])
        self.rng.bit_generator.state = state["rng"]

    def _check_keys(self, row: Mapping[str, Any]) -> None:
        if set(row) != set(self.fields):
            missing = sorted(set(self.fields) - set(row))
            extra = sorted(set(row) - set(self.fields))
            raise CompatibilityError(
                f"replay row does not match the buffer's fields: missing {missing}, unknown {extra}"
            )
