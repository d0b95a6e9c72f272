"""Algorithm 1's representation updates during finetuning.

Every executed step is recorded as a trajectory, so the sc-VAE keeps training on the c-step windows
that the current policy actually plays (random-policy data shows the decoder only near-start states:
random Hopper episodes last ~18 steps). After each update the latent bounds are refreshed and every
stored latent action is re-encoded from its executed sequence, so that the critic's Q(s, a) keeps
describing what was played under the new decoder. The actor can be refitted too (`refit_actor`),
so that its latent actions keep decoding to the sequences it played before the update. Measured on
Hopper-v5 (docs/benchmarks.md, experiments 9 and 15): the re-encoding, not the actor's drift, made
runs fall; with `reencode = false` the online updates stay stable.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from marskit.data.episodes import Episode
from marskit.data.windows import Windows, make_windows
from marskit.learners import ReplayBuffer
from marskit.representation import Representation, RepresentationTrainer

_ENCODE_CHUNK = 8192
_BOUND_SAMPLE = 50_000
REFIT_STATES = 4096  # stored states whose played sequences the actor keeps across an update
REFIT_BATCH = 256
REFIT_LR = 1e-3


class OnlineRepresentation:
    """Records executed steps, updates the representation on them, re-encodes the replay buffer."""

    def __init__(
        self,
        representation: Representation,
        trainer: RepresentationTrainer,
        base_episodes: list[Episode],
        seed: int,
    ) -> None:
        self.representation = representation
        self.trainer = trainer
        self.base_episodes = base_episodes
        self.rng = np.random.default_rng(seed)
        self.online: list[Episode] = []
        self._obs: list[np.ndarray] = []
        self._actions: list[np.ndarray] = []

    def start_episode(self, obs: np.ndarray) -> None:
        self._close_episode()
        self._obs = [np.asarray(obs, dtype=np.float32).reshape(1, -1)]
        self._actions = []

    def record(self, info: dict[str, Any]) -> None:
        """Append the steps of one decision (the executor's privileged `info`)."""
        self._obs.append(np.asarray(info["observations"][1:], dtype=np.float32))
        self._actions.append(np.asarray(info["executed_actions"], dtype=np.float32))

    def windows(self) -> Windows:
        rep = self.representation
        # episodes shorter than c hold no window; dropping them here keeps make_windows quiet
        episodes = [e for e in self.base_episodes + self.online + self._current() if len(e) >= rep.interval]
        return make_windows(episodes, rep.interval, rep.action_low, rep.action_high)

    def update(self, steps: int, batch_size: int, buffer: ReplayBuffer | None) -> dict[str, float]:
        """`steps` sc-VAE gradient steps on all recorded windows, new bounds, re-encoded `buffer`."""
        windows = self.windows()
        metrics: dict[str, float] = {}
        for _ in range(steps):
            metrics = self.trainer.step(self.trainer.sample(windows, batch_size))
        sample = self.rng.choice(len(windows), min(len(windows), _BOUND_SAMPLE), replace=False)
        self.trainer.refresh_bounds(windows.subset(np.sort(sample)))
        if buffer is not None:
            self.reencode(buffer)
        return metrics

    def reencode(self, buffer: ReplayBuffer) -> None:
        """Rewrite every stored latent action as the encoding of its executed sequence."""
        rep = self.representation
        size, c = len(buffer), rep.interval
        data = buffer.data
        for start in range(0, size, _ENCODE_CHUNK):
            rows = slice(start, min(size, start + _ENCODE_CHUNK))
            sequences = data["sequence"][rows].reshape(-1, c, rep.act_dim)
            states = data["states"][rows].reshape(-1, c + 1, rep.obs_dim)
            data["action"][rows] = rep.encode(sequences, states)

    def state(self) -> dict[str, Any]:
        episodes = self.online + self._current()
        return {
            "trainer": self.trainer.state(),
            "rng": self.rng.bit_generator.state,
            "observations": [e.observations for e in episodes],
            "actions": [e.actions for e in episodes],
            "open": bool(self._obs),
        }

    def load_state(self, state: dict[str, Any]) -> None:
        self.trainer.load_state(state["trainer"])
        self.rng.bit_generator.state = state["rng"]
        episodes = [_episode(o, a) for o, a in zip(state["observations"], state["actions"], strict=True)]
        if state["open"] and episodes:
            last = episodes.pop()
            self._obs, self._actions = [last.observations], [last.actions]
        else:
            self._obs, self._actions = [], []
        self.online = episodes

    def _close_episode(self) -> None:
        if self._actions:
            self.online.extend(self._current())
        self._obs, self._actions = [], []

    def _current(self) -> list[Episode]:
        if not self._actions:
            return []
        return [_episode(np.concatenate(self._obs), np.concatenate(self._actions))]


def played_sequences(representation: Representation, actor: nn.Module, states: torch.Tensor) -> torch.Tensor:
    """The sequences the actor's latent actions decode to on `states`, before an update moves them."""
    with torch.no_grad():
        return representation.decode_tensor(states, actor(states))


def refit_actor(
    representation: Representation,
    actor: nn.Module,
    states: torch.Tensor,
    targets: torch.Tensor,
    steps: int,
    rng: np.random.Generator,
) -> dict[str, float]:
    """Fit the actor through the frozen, updated decoder to play `targets` again.

    Returns the squared error of the played sequences on all `states`, before (`actor_drift`) and
    after (`actor_refit_loss`) the refit.
    """
    optimizer = torch.optim.Adam(actor.parameters(), lr=REFIT_LR)
    drift = _played_error(representation, actor, states, targets)
    representation.model.requires_grad_(False)
    try:
        for _ in range(steps):
            rows = torch.as_tensor(rng.integers(0, len(states), REFIT_BATCH), device=states.device)
            decoded = representation.decode_tensor(states[rows], actor(states[rows]))
            loss = F.mse_loss(decoded, targets[rows])
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
    finally:
        representation.model.requires_grad_(True)
    return {"actor_drift": drift, "actor_refit_loss": _played_error(representation, actor, states, targets)}


def _played_error(
    representation: Representation, actor: nn.Module, states: torch.Tensor, targets: torch.Tensor
) -> float:
    return float(F.mse_loss(played_sequences(representation, actor, states), targets))


def _episode(observations: np.ndarray, actions: np.ndarray) -> Episode:
    steps = len(actions)
    return Episode(observations, actions, np.zeros(steps), np.zeros(steps, bool), np.zeros(steps, bool))


def pad_states(observations: np.ndarray, length: int) -> np.ndarray:
    """s_t..s_{t+k} padded to `length` rows by repeating the last (an episode ended early)."""
    if len(observations) >= length:
        return observations[:length]
    pad = np.repeat(observations[-1:], length - len(observations), axis=0)
    return np.concatenate([observations, pad])
