"""The sc-VAE network (paper Table 3): conditional encoder and decoder with heads.

The encoder's condition is either the whole window of states s_t..s_{t+c} ("window") or the
start state s_t alone ("start", the condition layer of the paper's Table 3). With the window, z can
carry the state change the sequence causes instead of the sequence itself.

Every tensor the decoder needs at decision time (weights, standardisation statistics, latent
bounds, action bounds) is a parameter or buffer of `ScVAE`, so its `state_dict` is the whole
`model.safetensors` of an artifact.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
from torch import Tensor, nn
from torch.nn import functional as F

from marskit.errors import ArtifactError

FORMAT = "marskit.sc_vae"
FORMAT_VERSION = 1
LOG_STD_MIN, LOG_STD_MAX = -4.0, 15.0


@dataclass(frozen=True)
class ModelConfig:
    """The shape of one sc-VAE: what `config.json` of a representation artifact holds."""

    interval: int
    latent_dim: int
    hidden: int
    obs_dim: int
    act_dim: int
    use_scale: bool
    use_dynamics: bool
    action_head: str
    log_std_min: float = LOG_STD_MIN
    log_std_max: float = LOG_STD_MAX
    encoder_condition: str = "window"  # "window": s_t..s_{t+c}; "start": s_t (absent = "window")

    def to_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "format_version": FORMAT_VERSION, **asdict(self)}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> ModelConfig:
        if values.get("format") != FORMAT:
            raise ArtifactError(f"config.json is not a {FORMAT} model (format {values.get('format')!r})")
        if int(values.get("format_version", 0)) > FORMAT_VERSION:
            raise ArtifactError("the representation was written by a newer marskit; upgrade marskit")
        try:
            return cls(**{k: v for k, v in values.items() if k not in ("format", "format_version")})
        except TypeError as exc:
            raise ArtifactError(f"config.json does not describe an sc-VAE: {exc}") from None


@dataclass(frozen=True)
class Outputs:
    """One forward pass: posterior, sample and every head (None where the head is off)."""

    mean: Tensor  # (B, d1)
    log_std: Tensor  # (B, d1), clamped
    actions: Tensor  # (B, c, act_dim) u_hat
    zeta: Tensor | None  # (B, act_dim) zeta_hat
    residual: Tensor | None  # (B, obs_dim) delta_hat, standardised when the model standardises


class ScVAE(nn.Module):
    """Encoder q(z | u, condition, eta) and decoder p(z, s_t, eta) with u, zeta and delta heads."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = c = config
        width, scale = c.hidden, int(c.use_scale)
        if c.encoder_condition not in ("window", "start"):
            raise ArtifactError(f"encoder_condition must be window or start, got {c.encoder_condition!r}")
        condition_states = c.interval + 1 if c.encoder_condition == "window" else 1
        self.enc_action = nn.Linear(c.interval * c.act_dim, width)
        self.enc_condition = nn.Linear(condition_states * c.obs_dim + scale, width)
        self.enc_hidden = nn.Linear(width, width)
        self.enc_mean = nn.Linear(width, c.latent_dim)
        self.enc_log_std = nn.Linear(width, c.latent_dim)
        self.dec_latent = nn.Linear(c.latent_dim, width)
        self.dec_condition = nn.Linear(c.obs_dim + scale, width)
        self.dec_hidden = nn.Linear(width, width)
        self.dec_actions = nn.Linear(width, c.interval * c.act_dim)
        self.dec_zeta = nn.Linear(width, c.act_dim) if c.use_scale else None
        self.dyn_hidden = nn.Linear(width, width) if c.use_dynamics else None
        self.dyn_residual = nn.Linear(width, c.obs_dim) if c.use_dynamics else None
        for name, size in (("state", c.obs_dim), ("residual", c.obs_dim)):
            self.register_buffer(f"{name}_mean", torch.zeros(size))
            self.register_buffer(f"{name}_std", torch.ones(size))
        self.register_buffer("latent_centre", torch.zeros(c.latent_dim))
        self.register_buffer("latent_half_width", torch.ones(c.latent_dim))
        self.register_buffer("action_low", -torch.ones(c.act_dim))
        self.register_buffer("action_high", torch.ones(c.act_dim))

    def normalize(self, states: Tensor) -> Tensor:
        return (states - self.state_mean) / self.state_std

    def encode(self, actions: Tensor, states: Tensor, eta: Tensor) -> tuple[Tensor, Tensor]:
        """Posterior mean and clamped log std from raw actions, raw states (B, c+1, O) and eta (B,)."""
        if self.config.encoder_condition == "start":
            states = states[:, :1]
        condition = self.normalize(states).flatten(1)
        if self.config.use_scale:
            condition = torch.cat([condition, eta[:, None]], dim=1)
        h = F.relu(self.enc_action(actions.flatten(1))) * F.relu(self.enc_condition(condition))
        h = F.relu(self.enc_hidden(h))
        log_std = self.enc_log_std(h).clamp(self.config.log_std_min, self.config.log_std_max)
        return self.enc_mean(h), log_std

    def trunk(self, z: Tensor, state: Tensor, eta: Tensor) -> Tensor:
        """The decoder's shared layers p_psi0(z, s_t, eta) on a raw state (B, O)."""
        condition = self.normalize(state)
        if self.config.use_scale:
            condition = torch.cat([condition, eta[:, None]], dim=1)
        g = F.relu(self.dec_latent(z)) * F.relu(self.dec_condition(condition))
        return F.relu(self.dec_hidden(g))

    def action_head(self, g: Tensor) -> Tensor:
        """u_hat = g_psi1(trunk): (B, c, act_dim), squashed into the action bounds for "tanh"."""
        raw = self.dec_actions(g).view(g.shape[0], self.config.interval, self.config.act_dim)
        if self.config.action_head == "tanh":
            centre = (self.action_high + self.action_low) / 2
            half = (self.action_high - self.action_low) / 2
            return centre + half * torch.tanh(raw)
        return raw

    def decode(self, z: Tensor, state: Tensor, eta: Tensor) -> Tensor:
        """Paper Eq. 5: the action sequence, clipped to the action bounds."""
        actions = self.action_head(self.trunk(z, state, eta))
        return torch.maximum(torch.minimum(actions, self.action_high), self.action_low)

    def forward(self, actions: Tensor, states: Tensor, eta: Tensor, noise: Tensor | None) -> Outputs:
        """Encode, sample z = mean + std * noise (mean alone when `noise` is None), run every head."""
        mean, log_std = self.encode(actions, states, eta)
        z = mean if noise is None else mean + log_std.exp() * noise
        g = self.trunk(z, states[:, 0], eta)
        zeta = self.dec_zeta(g) if self.dec_zeta is not None else None
        residual = None
        if self.dyn_hidden is not None and self.dyn_residual is not None:
            residual = self.dyn_residual(F.relu(self.dyn_hidden(g)))
        return Outputs(mean, log_std, self.action_head(g), zeta, residual)
