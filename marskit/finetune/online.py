"""Algorithm 1's representation updates during finetuning.

Every executed step is recorded as a trajectory, so the sc-VAE keeps training on the c-step windows
that the current policy actually plays, together with the pretraining data (random-policy episodes
are short: without these updates the decoder only ever sees states near the start). After each
update the latent bounds are refreshed. Stored latent actions keep the values that were played:
the critic's Q(s, a) is trained on the latent actions the actor chose.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from marskit.data.episodes import Episode
from marskit.data.windows import Windows, make_windows
from marskit.representation import Representation, RepresentationTrainer

BOUND_SAMPLE = 50_000  # windows encoded to refresh the latent bounds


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

    def update(self, steps: int) -> dict[str, float]:
        """`steps` sc-VAE gradient steps on all recorded windows, then new latent bounds."""
        windows = self.windows()
        metrics: dict[str, float] = {}
        for _ in range(steps):
            metrics = self.trainer.step(self.trainer.sample(windows))
        sample = self.rng.choice(len(windows), min(len(windows), BOUND_SAMPLE), replace=False)
        self.trainer.refresh_bounds(windows.subset(np.sort(sample)))
        return metrics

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


def _episode(observations: np.ndarray, actions: np.ndarray) -> Episode:
    steps = len(actions)
    return Episode(observations, actions, np.zeros(steps), np.zeros(steps, bool), np.zeros(steps, bool))
