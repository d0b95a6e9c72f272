"""Action adapters over a `FragmentaryInteraction`: each gives a learner one flat Box to act in.

- `FrameskipEnv`: one action, repeated for the whole sequence (the frameskip baseline);
- `AdvanceDecisionEnv`: the whole sequence, flattened (the advance-decision baseline);
- `LatentActionEnv`: a latent action decoded into the sequence by a representation (MARS).
The "ideal" baseline needs no adapter: it is the raw environment, observed every step.
"""

from __future__ import annotations

from typing import Any, Protocol, SupportsFloat, runtime_checkable

import gymnasium as gym
import numpy as np

from marskit.envs.fragmentary import FragmentaryInteraction
from marskit.errors import CompatibilityError

Step = tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]


@runtime_checkable
class Decoder(Protocol):
    """What `LatentActionEnv` needs from a representation (marskit's `Representation` is one)."""

    interval: int
    latent_dim: int
    obs_dim: int
    act_dim: int

    def decode(self, state: np.ndarray, latent_action: np.ndarray) -> np.ndarray:
        """(obs_dim,), (latent_dim + 1,) in [-1, 1] -> action sequence (interval, act_dim)."""
        ...


class _SequenceAdapter(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Shared checks: the wrapped env must be an executor, actions must have the adapter's shape.

    The first argument is named `env`, as gymnasium names it when it rebuilds a wrapper stack
    from `env.spec`.
    """

    def __init__(self, env: FragmentaryInteraction, **recorded: Any) -> None:
        if not isinstance(env, FragmentaryInteraction):
            raise CompatibilityError(
                f"{type(self).__name__} wraps a FragmentaryInteraction, got {type(env).__name__}"
            )
        gym.utils.RecordConstructorArgs.__init__(self, _disable_deepcopy=True, **recorded)
        super().__init__(env)
        self.frag = env

    def _checked(self, action: Any) -> np.ndarray:
        shape = self.action_space.shape
        array = np.asarray(action, dtype=np.float32)
        if array.shape != shape:
            raise ValueError(f"expected an action of shape {shape}, got shape {array.shape}")
        return array


class FrameskipEnv(_SequenceAdapter):
    """The policy outputs one action; the executor repeats it until the next observation."""

    def __init__(self, env: FragmentaryInteraction) -> None:
        super().__init__(env)
        box = self.frag.action_space
        self.action_space = gym.spaces.Box(box.low[0], box.high[0], dtype=np.float32)

    def step(self, action: Any) -> Step:
        single = self._checked(action)
        return self.frag.step(np.broadcast_to(single, self.frag.action_space.shape))


class AdvanceDecisionEnv(_SequenceAdapter):
    """The policy outputs the whole sequence, flattened to (sequence_length * act_dim,)."""

    def __init__(self, env: FragmentaryInteraction) -> None:
        super().__init__(env)
        box = self.frag.action_space
        low, high = box.low.reshape(-1), box.high.reshape(-1)
        self.action_space = gym.spaces.Box(low, high, dtype=np.float32)

    def step(self, action: Any) -> Step:
        flat = self._checked(action)
        return self.frag.step(flat.reshape(self.frag.action_space.shape))


class LatentActionEnv(_SequenceAdapter):
    """The policy outputs a latent action (a_z, a_eta) in [-1, 1]^(latent_dim + 1); the
    representation decodes it, with the current observation, into the action sequence.

    `info` gains `latent_action` (as clipped to the box) and `action_sequence` (the decoded u_t),
    which the finetune stage stores.
    """

    def __init__(self, env: FragmentaryInteraction, representation: Decoder) -> None:
        super().__init__(env, representation=representation)
        _check_fits(self.frag, representation)
        self.representation = representation
        size = int(representation.latent_dim) + 1
        self.action_space = gym.spaces.Box(-1.0, 1.0, (size,), dtype=np.float32)
        self._obs: np.ndarray | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.frag.reset(seed=seed, options=options)
        self._obs = obs
        return obs, info

    def step(self, action: Any) -> Step:
        if self._obs is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        latent = self._checked(action)
        if not np.isfinite(latent).all():
            raise ValueError("the latent action contains NaN or inf; no step was executed")
        latent = np.clip(latent, -1.0, 1.0)
        sequence = np.asarray(self.representation.decode(self._obs, latent), dtype=np.float32)
        obs, reward, terminated, truncated, info = self.frag.step(sequence)
        self._obs = obs
        info["latent_action"] = latent
        info["action_sequence"] = sequence
        return obs, reward, terminated, truncated, info


def _check_fits(frag: FragmentaryInteraction, representation: Any) -> None:
    """Refuse a representation decoded for another interval or other spaces, saying both values."""
    if not isinstance(representation, Decoder):
        raise CompatibilityError(
            "the representation needs interval, latent_dim, obs_dim, act_dim and decode(state, "
            f"latent_action); {type(representation).__name__} lacks some of them"
        )
    length = frag.sequence_length
    pairs = [
        ("interval", representation.interval, "the executor's sequence length", length),
        ("obs_dim", representation.obs_dim, "the environment's obs_dim", frag.obs_dim),
        ("act_dim", representation.act_dim, "the environment's act_dim", frag.act_dim),
    ]
    for name, theirs, what, ours in pairs:
        if int(theirs) != ours:
            raise CompatibilityError(
                f"representation {name} is {theirs} but {what} is {ours}; "
                "use a representation pretrained for this environment and interval"
            )
