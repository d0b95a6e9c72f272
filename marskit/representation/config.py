"""The sc-VAE pretraining config; the same object goes into the run and the artifact."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal

from marskit.core.config import setting
from marskit.envs.schedules import MAX_INTERVAL
from marskit.errors import ConfigError

Reduction = Literal["sum", "mean"]
ActionHead = Literal["tanh", "linear"]
EncoderCondition = Literal["window", "start"]


@dataclass(frozen=True)
class RepresentationConfig:
    """Hyperparameters of the sc-VAE and its pretraining; defaults are the measured better setting."""

    interval: int = setting(8, "c: actions per window, the executor's c_max (paper default 8)")
    latent_dim: int = setting(8, "d1: size of the latent z (paper default 8)")
    hidden: int = setting(256, "width of every hidden layer (paper Table 3: 256)")
    kl_weight: float = setting(0.05, 'weight of KL(q || N(0, I)); 0.5 with "mean" collapses the latent')
    beta: float = setting(5.0, "weight of the dynamics term beta * L_dy (paper Eq. 8: 5)")
    lr: float = setting(1e-4, "Adam learning rate (paper Table 4: 1e-4)")
    batch_size: int = setting(128, "windows per gradient step (paper Table 4: 128)")
    steps: int = setting(20_000, "gradient steps of pretraining")
    seed: int = setting(0, "seeds weights, the train/validation split, batches and the reparameterisation")
    val_fraction: float = setting(0.1, "share of episodes held out for validation (0 = no validation)")
    standardize_states: bool = setting(True, "standardise states and residuals with dataset statistics")
    use_scale: bool = setting(True, "condition on eta and predict zeta (False: a c-VAE, the ablation)")
    use_dynamics: bool = setting(True, "the dynamics head and beta * L_dy (paper Eq. 6-7)")
    reduction: Reduction = setting("sum", '"sum": terms summed over elements; "mean": per element (paper)')
    action_head: ActionHead = setting(
        "tanh", '"tanh": u_hat squashed into the bounds; "linear": clip at decode'
    )
    patience: int = setting(0, "evaluations without a better validation loss before stopping (0 = never)")
    eval_interval: int = setting(500, "steps between train/validation logs (and progress updates)")
    checkpoint_interval: int = setting(
        2_000, "steps between resumable checkpoints (a multiple of eval_interval)"
    )
    bound_percentiles: tuple[float, float] = setting(
        (2.0, 98.0), "latent bounds: percentiles of encoded means"
    )
    eta_weight: float = setting(
        0.0, "weight of the eta-steering term (0 = off): decoded eta must follow a_eta"
    )
    encoder_condition: EncoderCondition = setting(
        "window", 'encoder sees s_t..s_{t+c} ("window") or s_t ("start")'
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(f"{f.name} must be a finite number, got {value}")
        positive = ("interval", "latent_dim", "hidden", "batch_size", "eval_interval", "checkpoint_interval")
        for name in positive:
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.interval > MAX_INTERVAL:
            raise ConfigError(f"interval must be at most {MAX_INTERVAL:,} steps, got {self.interval}")
        if self.steps < 0 or self.patience < 0:
            raise ConfigError(f"steps and patience must be >= 0, got {self.steps} and {self.patience}")
        if self.kl_weight < 0 or self.beta < 0 or self.lr <= 0 or self.eta_weight < 0:
            raise ConfigError("kl_weight, beta and eta_weight must be >= 0 and lr > 0")
        if not 0.0 <= self.val_fraction < 1.0:
            raise ConfigError(f"val_fraction must be in [0, 1), got {self.val_fraction}")
        if self.checkpoint_interval % self.eval_interval:
            raise ConfigError("checkpoint_interval must be a multiple of eval_interval")
        low, high = self.bound_percentiles
        if not 0.0 <= low < high <= 100.0:
            raise ConfigError(f"bound_percentiles must satisfy 0 <= low < high <= 100, got {low, high}")
        if self.reduction not in ("sum", "mean") or self.action_head not in ("tanh", "linear"):
            raise ConfigError("reduction must be sum|mean and action_head tanh|linear")
        if self.encoder_condition not in ("window", "start"):
            raise ConfigError(f"encoder_condition must be window or start, got {self.encoder_condition!r}")
