"""Trained policies as artifacts: an actor plus, for MARS, the representation it decodes through.

`load_policy(ref).act(obs)` returns the action sequence (c, act_dim) that the executor plays,
deterministically, with nothing but marskit (no learner, no training config) needed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from marskit.artifacts import Artifact, ArtifactStore
from marskit.data.policies import SequencePolicy, register_policy_loader
from marskit.errors import DatasetError
from marskit.finetune.methods import to_box
from marskit.learners.networks import actor_from_tensors
from marskit.representation import Representation

ACTOR = "actor."
REPRESENTATION = "representation."


@dataclass
class Policy:
    """A deterministic policy that maps an observation to the action sequence to send."""

    method: str
    actor: nn.Module
    sequence_length: int
    action_low: np.ndarray
    action_high: np.ndarray
    environment: dict[str, Any]
    schedule: str | None
    representation: Representation | None = None
    ref: str | None = None

    @property
    def interval(self) -> int:
        return self.sequence_length

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        """(obs_dim,) -> (c, act_dim), or (B, obs_dim) -> (B, c, act_dim), inside the action bounds."""
        obs = np.asarray(obs, dtype=np.float32)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        device = next(self.actor.parameters()).device
        action = self.actor(torch.as_tensor(batch, device=device)).cpu().numpy()
        sequences = self.sequences(batch, action)
        return sequences[0] if single else sequences

    def sequences(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The action sequences that actor outputs `action` (B, n) in [-1, 1] stand for."""
        act_dim = len(self.action_low)
        if self.method == "mars":
            assert self.representation is not None
            return np.asarray(self.representation.decode(obs, action), dtype=np.float32)
        if self.method == "advance":
            low = np.tile(self.action_low, self.sequence_length)
            high = np.tile(self.action_high, self.sequence_length)
            return to_box(action, low, high).reshape(len(obs), self.sequence_length, act_dim)
        repeated = to_box(action, self.action_low, self.action_high)  # frameskip and ideal
        return np.repeat(repeated[:, None, :], self.sequence_length, axis=1)

    def to(self, device: torch.device | str) -> Policy:
        self.actor.to(device)
        if self.representation is not None:
            self.representation.to(device)
        return self


def policy_tensors(actor: dict[str, torch.Tensor], representation: Representation | None) -> dict:
    tensors = {ACTOR + k: v for k, v in actor.items()}
    if representation is not None:
        tensors.update({REPRESENTATION + k: v for k, v in representation.tensors().items()})
    return tensors


def policy_from_artifact(artifact: Artifact, device: torch.device | str = "cpu") -> Policy:
    config = artifact.model_config()
    tensors = artifact.tensors()
    actor = actor_from_tensors(_prefixed(tensors, ACTOR), device)
    representation = None
    if config["method"] == "mars":
        representation = Representation.from_tensors(
            config["representation"], _prefixed(tensors, REPRESENTATION)
        ).to(device)
    return Policy(
        method=config["method"],
        actor=actor,
        sequence_length=int(config["sequence_length"]),
        action_low=np.asarray(config["action_low"], dtype=np.float32),
        action_high=np.asarray(config["action_high"], dtype=np.float32),
        environment=artifact.manifest["environment"],
        schedule=config.get("schedule"),
        representation=representation,
        ref=artifact.ref,
    )


def load_policy(ref: str | Path, device: torch.device | str = "cpu") -> Policy:
    """Load and verify a policy artifact (`name`, `name:vK`, `name:latest` or a folder)."""
    return policy_from_artifact(ArtifactStore().load(ref, kind="policy"), device)


def _prefixed(tensors: dict[str, torch.Tensor], prefix: str) -> dict[str, torch.Tensor]:
    return {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}


def sequence_policy(ref: str, space: gym.spaces.Box) -> SequencePolicy:
    """A policy artifact by ref, played open loop, as a collection policy (`marskit collect --policy REF`)."""
    policy = load_policy(ref)
    act_dim = policy.environment.get("act_dim", space.shape[0])
    if act_dim != space.shape[0]:
        raise DatasetError(
            f"policy {policy.ref} acts in {policy.environment.get('id')} ({act_dim} actions), "
            f"not in an environment with {space.shape[0]}"
        )
    return SequencePolicy(policy, space)


register_policy_loader(sequence_policy)
