"""Algorithm 1's representation updates during finetuning.

Every executed step is recorded as a trajectory, so the sc-VAE keeps training on the c-step windows
that the current policy actually plays, together with the pretraining data (random-policy episodes
are short: without these updates the decoder only ever sees states near the start). After each
update the latent bounds are refreshed. Stored latent actions keep the values that were played,
so the critic's Q(s, a) is trained on the latent actions the actor chose, unless `relabel` is
asked for: then a stored latent action whose decoded sequence no longer matches the executed one
(an error above a factor times that of a fresh encoding) is replaced by the fresh encoding of
what was executed, with its a_eta kept as played.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from marskit.data.episodes import Episode
from marskit.data.windows import Windows, make_windows
from marskit.learners import ReplayBuffer
from marskit.representation import Representation, RepresentationTrainer

BOUND_SAMPLE = 50_000  # windows encoded to refresh the latent bounds
RELABEL_CHUNK = 8192  # stored decisions encoded and decoded at once


class OnlineRepresentation:
    """Records executed steps and updates the representation on them and on the pretraining data."""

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
        self._steps = 0  # steps recorded in the open episode
        # per recorded decision: (episode index, first step, steps executed); decision i is replay row i
        self.decisions: list[tuple[int, int, int]] = []

    def start_episode(self, obs: np.ndarray) -> None:
        self._close_episode()
        self._obs = [np.asarray(obs, dtype=np.float32).reshape(1, -1)]
        self._actions = []
        self._steps = 0

    def record(self, info: dict[str, Any]) -> None:
        """Append the steps of one decision (the executor's privileged `info`)."""
        actions = np.asarray(info["executed_actions"], dtype=np.float32)
        self._obs.append(np.asarray(info["observations"][1:], dtype=np.float32))
        self._actions.append(actions)
        self.decisions.append((len(self.online), self._steps, len(actions)))
        self._steps += len(actions)

    def windows(self) -> Windows:
        rep = self.representation
        # episodes shorter than c hold no window; dropping them here keeps make_windows quiet
        episodes = [e for e in self.base_episodes + self.online + self._current() if len(e) >= rep.interval]
        return make_windows(episodes, rep.interval, rep.action_low, rep.action_high)

    def update(self, steps: int) -> dict[str, float]:
        """`steps` sc-VAE gradient steps on all recorded windows, then new latent bounds."""
        windows = self.windows()
        metrics: dict[str, float] = {}
        for _ in range(steps):
            metrics = self.trainer.step(self.trainer.sample(windows))
        sample = self.rng.choice(len(windows), min(len(windows), BOUND_SAMPLE), replace=False)
        self.trainer.refresh_bounds(windows.subset(np.sort(sample)))
        return metrics

    def relabel(self, replay: ReplayBuffer, factor: float) -> dict[str, float]:
        """Re-encode the stored latent actions that the updated decoder no longer plays as executed.

        Only full c-step decisions are candidates. A row is relabelled when its decoded sequence's
        squared error exceeds `factor` times the mean error of fresh encodings of the same rows, and
        the fresh encoding does better; a_eta stays as played (the actor chose the scale).
        """
        rep, c = self.representation, self.representation.interval
        first = len(self.decisions) - len(replay)  # older decisions were overwritten in the ring
        candidates = [i for i in range(first, len(self.decisions)) if self.decisions[i][2] == c]
        if not candidates:
            return {"relabelled": 0.0, "stored_error": float("nan"), "fresh_error": float("nan")}
        episodes = self.online + self._current()
        stored_errors, fresh_errors, fresh_parts, rows_parts = [], [], [], []
        for start in range(0, len(candidates), RELABEL_CHUNK):
            chunk = candidates[start : start + RELABEL_CHUNK]
            where = [self.decisions[i][:2] for i in chunk]
            sequences = np.stack([episodes[e].actions[t : t + c] for e, t in where])
            states = np.stack([episodes[e].observations[t : t + c + 1] for e, t in where])
            rows = np.asarray(chunk) % replay.capacity
            stored = replay.data["action"][rows]
            fresh = rep.encode(sequences, states)
            fresh[:, -1] = stored[:, -1]
            stored_errors.append(_squared_error(rep.decode(states[:, 0], stored), sequences))
            fresh_errors.append(_squared_error(rep.decode(states[:, 0], fresh), sequences))
            fresh_parts.append(fresh)
            rows_parts.append(rows)
        stored_error, fresh_error = np.concatenate(stored_errors), np.concatenate(fresh_errors)
        rows, fresh = np.concatenate(rows_parts), np.concatenate(fresh_parts)
        chosen = (stored_error > factor * fresh_error.mean()) & (fresh_error < stored_error)
        replay.data["action"][rows[chosen]] = fresh[chosen]
        return {
            "relabelled": float(chosen.mean()),
            "stored_error": float(stored_error.mean()),
            "fresh_error": float(fresh_error.mean()),
        }

    def state(self) -> dict[str, Any]:
        episodes = self.online + self._current()
        return {
            "trainer": self.trainer.state(),
            "rng": self.rng.bit_generator.state,
            "observations": [e.observations for e in episodes],
            "actions": [e.actions for e in episodes],
            "open": bool(self._obs),
            "decisions": np.asarray(self.decisions, dtype=np.int64).reshape(-1, 3),
        }

    def load_state(self, state: dict[str, Any]) -> None:
        self.trainer.load_state(state["trainer"])
        self.rng.bit_generator.state = state["rng"]
        episodes = [_episode(o, a) for o, a in zip(state["observations"], state["actions"], strict=True)]
        if state["open"] and episodes:
            last = episodes.pop()
            self._obs, self._actions, self._steps = [last.observations], [last.actions], len(last)
        else:
            self._obs, self._actions, self._steps = [], [], 0
        self.online = episodes
        decisions = np.asarray(state.get("decisions", []), dtype=np.int64).reshape(-1, 3)
        self.decisions = [(int(e), int(t), int(k)) for e, t, k in decisions]

    def _close_episode(self) -> None:
        if self._actions:
            self.online.extend(self._current())
        self._obs, self._actions = [], []

    def _current(self) -> list[Episode]:
        if not self._actions:
            return []
        return [_episode(np.concatenate(self._obs), np.concatenate(self._actions))]


def _squared_error(decoded: np.ndarray, executed: np.ndarray) -> np.ndarray:
    return ((decoded - executed) ** 2).mean(axis=(1, 2))


def _episode(observations: np.ndarray, actions: np.ndarray) -> Episode:
    steps = len(actions)
    return Episode(observations, actions, np.zeros(steps), np.zeros(steps, bool), np.zeros(steps, bool))
