"""`Representation`: the trained sc-VAE as other code uses it (encode, decode, bounds, save, load).

A latent action is the policy-space vector in [-1, 1]^(latent_dim + 1): a_z, then a_eta.
decode: z = centre + a_z * half_width, eta = (a_eta + 1) / 2, u = decoder(z, s_t, eta) clipped to
the action bounds. encode is the inverse on data: a_z = (mean - centre) / half_width clipped to
[-1, 1], a_eta = 2 * eta(u) - 1. Without the scale condition (`use_scale` off) a_eta is ignored.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import torch
from torch import Tensor

from marskit.artifacts import Artifact, ArtifactStore
from marskit.errors import ArtifactError, CompatibilityError
from marskit.representation.losses import transition_scale_torch
from marskit.representation.model import ModelConfig, ScVAE

KIND = "representation"
ArrayT = TypeVar("ArrayT", np.ndarray, Tensor)


class Representation:
    """A trained sc-VAE with its statistics and latent bounds; decodes latent actions to sequences."""

    def __init__(self, model: ScVAE, artifact: Artifact | None = None) -> None:
        self.model = model
        self.artifact = artifact  # where it was loaded from, for the parents of a child artifact

    @classmethod
    def create(
        cls, config: ModelConfig, action_low: np.ndarray, action_high: np.ndarray, seed: int
    ) -> Representation:
        """A freshly initialised sc-VAE (weights drawn from `seed` alone)."""
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            model = ScVAE(config)
        model.action_low.copy_(torch.as_tensor(action_low, dtype=torch.float32))
        model.action_high.copy_(torch.as_tensor(action_high, dtype=torch.float32))
        return cls(model)

    @classmethod
    def from_tensors(cls, model_config: dict[str, Any], tensors: dict[str, Tensor]) -> Representation:
        """Rebuild from `model_config()` and `tensors()` (what another artifact may embed)."""
        model = ScVAE(ModelConfig.from_dict(model_config))
        try:
            model.load_state_dict(tensors, strict=True)
        except RuntimeError as exc:
            raise ArtifactError(f"the tensors do not fit the sc-VAE config: {exc}") from None
        return cls(model.eval())

    # -- description -----------------------------------------------------------------------------
    @property
    def interval(self) -> int:
        return self.model.config.interval

    @property
    def latent_dim(self) -> int:
        return self.model.config.latent_dim

    @property
    def obs_dim(self) -> int:
        return self.model.config.obs_dim

    @property
    def act_dim(self) -> int:
        return self.model.config.act_dim

    @property
    def action_low(self) -> np.ndarray:
        return self.model.action_low.cpu().numpy().copy()

    @property
    def action_high(self) -> np.ndarray:
        return self.model.action_high.cpu().numpy().copy()

    @property
    def device(self) -> torch.device:
        return self.model.action_low.device

    def model_config(self) -> dict[str, Any]:
        return self.model.config.to_dict()

    def tensors(self) -> dict[str, Tensor]:
        """Every weight, statistic and bound by its `model.safetensors` name (CPU copies)."""
        return {k: v.detach().cpu().clone() for k, v in self.model.state_dict().items()}

    def to(self, device: torch.device | str) -> Representation:
        self.model.to(device)
        return self

    def check_compatible(self, obs_dim: int, act_dim: int, interval: int | None = None) -> None:
        """Refuse an environment or executor of another size (CompatibilityError)."""
        if (obs_dim, act_dim) != (self.obs_dim, self.act_dim):
            raise CompatibilityError(
                f"the representation is for obs_dim {self.obs_dim} / act_dim {self.act_dim}, "
                f"the environment has {obs_dim} / {act_dim}; pretrain one on this environment's data"
            )
        if interval is not None and interval != self.interval:
            raise CompatibilityError(
                f"the representation decodes {self.interval}-step sequences but the executor's "
                f"c_max is {interval}; use --interval {interval} when pretraining"
            )

    # -- encode / decode -------------------------------------------------------------------------
    def set_bounds(self, centre: Tensor, half_width: Tensor) -> None:
        self.model.latent_centre.copy_(centre)
        self.model.latent_half_width.copy_(half_width.clamp_min(1e-6))

    @torch.no_grad()
    def encode(self, actions: ArrayT, states: ArrayT) -> ArrayT:
        """Latent actions (B, d1 + 1) of sequences (B, c, act_dim) seen from states (B, c + 1, O)."""
        a, s = self._tensor(actions, 3), self._tensor(states, 3)
        if a.shape[1:] != (self.interval, self.act_dim) or s.shape[1:] != (self.interval + 1, self.obs_dim):
            raise CompatibilityError(
                f"encode expects actions (B, {self.interval}, {self.act_dim}) and states "
                f"(B, {self.interval + 1}, {self.obs_dim}), got {tuple(a.shape)} and {tuple(s.shape)}"
            )
        m = self.model
        eta, _ = transition_scale_torch(a, m.action_low, m.action_high)
        mean, _ = m.encode(a, s, eta)
        a_z = ((mean - m.latent_centre) / m.latent_half_width).clamp(-1.0, 1.0)
        latent = torch.cat([a_z, (2 * eta - 1)[:, None]], dim=1)
        return self._out(latent, actions, np.ndim(actions) == 2)

    @torch.no_grad()
    def decode(self, state: ArrayT, latent_action: ArrayT) -> ArrayT:
        """Action sequence (c, act_dim) for one state, or (B, c, act_dim) for a batch (Eq. 5)."""
        s, latent = self._tensor(state, 2), self._tensor(latent_action, 2)
        if s.shape[1] != self.obs_dim or latent.shape[1] != self.latent_dim + 1 or len(s) != len(latent):
            raise CompatibilityError(
                f"decode expects states (B, {self.obs_dim}) and latent actions "
                f"(B, {self.latent_dim + 1}), got {tuple(s.shape)} and {tuple(latent.shape)}"
            )
        return self._out(self.decode_tensor(s, latent), state, np.ndim(state) == 1)

    def decode_tensor(self, state: Tensor, latent_action: Tensor) -> Tensor:
        """`decode` on tensors (B, O) and (B, d1 + 1) with gradients, for training through the decoder."""
        m = self.model
        latent = latent_action.clamp(-1.0, 1.0)
        z = m.latent_centre + latent[:, :-1] * m.latent_half_width
        return m.decode(z, state, (latent[:, -1] + 1) / 2)

    def _tensor(self, value: np.ndarray | Tensor, ndim: int) -> Tensor:
        t = torch.as_tensor(value, dtype=torch.float32, device=self.device)
        return t.unsqueeze(0) if t.dim() == ndim - 1 else t

    @staticmethod
    def _out(result: Tensor, like: Any, single: bool) -> Any:
        result = result[0] if single else result
        return result if isinstance(like, Tensor) else result.cpu().numpy()

    def quality(self, dataset: str | None = None, seed: int = 0, policy: Any = None) -> Any:
        """Reach, eta response, reconstruction and (with a `Policy`) replay: `marskit inspect`."""
        from marskit.representation.measure import measure_quality

        return measure_quality(self, dataset=dataset, seed=seed, policy=policy)

    # -- storage ---------------------------------------------------------------------------------
    def save(
        self,
        name: str,
        *,
        config: dict[str, Any],
        metrics: dict[str, Any],
        parents: list[dict[str, Any]],
        environment: dict[str, Any],
        store: ArtifactStore | None = None,
    ) -> Artifact:
        """Write a new version `name:vK` (kind "representation") and return it."""
        self.check_compatible(int(environment["obs_dim"]), int(environment["act_dim"]))
        artifact = (store or ArtifactStore()).save(
            kind=KIND,
            name=name,
            tensors=self.tensors(),
            model_config=self.model_config(),
            config=config,
            metrics=metrics,
            environment=environment,
            parents=parents,
        )
        self.artifact = artifact
        return artifact


def load_representation(
    ref: str | Path, device: torch.device | str = "cpu", store: ArtifactStore | None = None
) -> Representation:
    """Load `name`, `name:vK`, `name:latest` or an artifact folder, verifying every hash."""
    artifact = (store or ArtifactStore()).load(ref, kind=KIND)
    representation = Representation.from_tensors(artifact.model_config(), artifact.tensors())
    representation.artifact = artifact
    return representation.to(device)
