"""`RepresentationTrainer`: one Adam step of L_MARS on a `WindowBatch`, for pretraining and finetuning."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import Tensor

from marskit.core.device import resolve_device
from marskit.core.seeds import trainer_streams
from marskit.data.windows import WindowBatch, Windows
from marskit.representation.config import RepresentationConfig
from marskit.representation.losses import TERMS, eta_steering, loss_terms, total_loss
from marskit.representation.representation import Representation

EVAL_CHUNK = 8192
EVAL_MAX_WINDOWS = 50_000


class RepresentationTrainer:
    """Trains `representation` in place; owns the optimiser, the batch RNG and the noise RNG."""

    def __init__(
        self,
        representation: Representation,
        config: RepresentationConfig,
        device: torch.device | str = "cpu",
        seed: int = 0,
    ) -> None:
        self.device = resolve_device(device)
        self.representation = representation.to(self.device)
        self.model = representation.model.train()
        self.config = config
        fused = self.device.type in ("cpu", "cuda")
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.lr, fused=fused)
        batch_seed, noise_seed = trainer_streams(seed)
        self.generator = torch.Generator(device=self.device).manual_seed(noise_seed)
        self.rng = np.random.default_rng(batch_seed)
        self.steps = 0
        self._noise: Tensor | None = None

    def sample(self, windows: Windows, batch_size: int | None = None) -> WindowBatch:
        """A batch of windows drawn uniformly with the trainer's RNG (gathered in one numpy pass)."""
        indices = self.rng.integers(0, len(windows), batch_size or self.config.batch_size)
        return windows.batch(indices)

    def step(self, batch: WindowBatch) -> dict[str, float]:
        """One Adam step on L_MARS; returns every term and the total as floats."""
        actions, states, residual, eta, zeta = self._tensors(batch)
        noise = self._draw_noise(len(actions))
        out = self.model(actions, states, eta, noise)
        terms = loss_terms(self.model, out, actions, zeta, residual, self.config.reduction)
        loss = total_loss(terms, self.config.kl_weight, self.config.beta)
        if self.config.eta_weight > 0 and self.model.config.use_scale:
            steer = eta_steering(self.model, out.mean, states[:, 0], eta, self.generator)
            loss = loss + self.config.eta_weight * steer
        self.optimizer.zero_grad(set_to_none=False)
        loss.backward()
        self.optimizer.step()
        self.steps += 1
        values = torch.stack([loss.detach(), *(terms[t].detach() for t in TERMS)]).tolist()
        return dict(zip(("loss", *TERMS), values, strict=True))

    @torch.no_grad()
    def evaluate(self, windows: Windows) -> dict[str, float]:
        """Losses with z = posterior mean, and the relative reconstruction error of encode -> decode.

        relative_error = MSE(decode(encode(u)), u) / Var(u) (per element, over these windows): 0 is
        perfect, 1 is as good as always decoding the mean action.
        """
        indices = _evaluation_indices(len(windows))
        sums: dict[str, float] = dict.fromkeys(("loss", *TERMS, "sq_error", "abs_decoded"), 0.0)
        width = self.model.config.interval * self.model.config.act_dim
        first = torch.zeros(width, dtype=torch.float64, device=self.device)
        second = torch.zeros_like(first)
        for start in range(0, len(indices), EVAL_CHUNK):
            actions, states, residual, eta, zeta = self._tensors(
                windows.batch(indices[start : start + EVAL_CHUNK])
            )
            out = self.model(actions, states, eta, None)
            terms = loss_terms(self.model, out, actions, zeta, residual, self.config.reduction)
            terms["loss"] = total_loss(terms, self.config.kl_weight, self.config.beta)
            decoded = self.model.decode(out.mean, states[:, 0], eta)
            n = len(actions)
            for key, value in terms.items():
                sums[key] += float(value) * n
            sums["sq_error"] += float((decoded - actions).square().mean(dim=(1, 2)).sum())
            sums["abs_decoded"] += float(decoded.abs().mean(dim=(1, 2)).sum())
            flat = actions.flatten(1).double()
            first += flat.sum(0)
            second += flat.square().sum(0)
        total = len(indices)
        variance = float((second / total - (first / total) ** 2).mean())
        result = {key: sums[key] / total for key in ("loss", *TERMS)}
        result["relative_error"] = sums["sq_error"] / total / max(variance, 1e-12)
        result["decoded_abs_action"] = sums["abs_decoded"] / total
        result["data_abs_action"] = _abs_mean(windows, indices)
        return result

    @torch.no_grad()
    def refresh_bounds(self, windows: Windows, percentiles: tuple[float, float] | None = None) -> None:
        """Latent bounds = per-dimension percentiles (2nd, 98th) of the encoded means of `windows`."""
        low_pct, high_pct = percentiles or self.config.bound_percentiles
        indices = _evaluation_indices(len(windows), limit=200_000)
        means = []
        for start in range(0, len(indices), EVAL_CHUNK):
            actions, states, _, eta, _ = self._tensors(windows.batch(indices[start : start + EVAL_CHUNK]))
            means.append(self.model.encode(actions, states, eta)[0])
        encoded = torch.cat(means).double()
        low = torch.quantile(encoded, low_pct / 100.0, dim=0)
        high = torch.quantile(encoded, high_pct / 100.0, dim=0)
        self.representation.set_bounds(((low + high) / 2).float(), ((high - low) / 2).float())

    def state(self) -> dict[str, Any]:
        """Everything a resumed run needs: weights, optimiser moments, both RNG states, the step."""
        return {
            "model": self.model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "generator": self.generator.get_state(),
            "rng": self.rng.bit_generator.state,
            "steps": self.steps,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.generator.set_state(state["generator"].cpu())
        self.rng.bit_generator.state = state["rng"]
        self.steps = int(state["steps"])

    def _tensors(self, batch: WindowBatch) -> tuple[Tensor, ...]:
        fields = (batch.actions, batch.states, batch.residual, batch.eta, batch.zeta)
        return tuple(torch.as_tensor(f, dtype=torch.float32).to(self.device) for f in fields)

    def _draw_noise(self, batch_size: int) -> Tensor:
        shape = (batch_size, self.model.config.latent_dim)
        if self._noise is None or self._noise.shape != shape:
            self._noise = torch.empty(shape, device=self.device)
        return self._noise.normal_(generator=self.generator)


def set_statistics(representation: Representation, windows: Windows) -> None:
    """Standardise states and residuals with the mean and std of `windows` (stored in the model)."""
    c = windows.interval
    first = windows.observations[windows.obs_starts].astype(np.float64)
    residual = windows.observations[windows.obs_starts + c].astype(np.float64) - first
    model = representation.model
    for name, values in (("state", first), ("residual", residual)):
        getattr(model, f"{name}_mean").copy_(torch.as_tensor(values.mean(0), dtype=torch.float32))
        std = np.maximum(values.std(0), 1e-3)
        getattr(model, f"{name}_std").copy_(torch.as_tensor(std, dtype=torch.float32))


def _evaluation_indices(count: int, limit: int = EVAL_MAX_WINDOWS) -> np.ndarray:
    """Every window, or `limit` evenly spaced ones (deterministic, no RNG consumed)."""
    if count <= limit:
        return np.arange(count)
    return np.linspace(0, count - 1, limit).round().astype(np.int64)


def _abs_mean(windows: Windows, indices: np.ndarray) -> float:
    starts = windows.act_starts[indices, None] + np.arange(windows.interval)
    return float(np.abs(windows.actions[starts]).mean())
