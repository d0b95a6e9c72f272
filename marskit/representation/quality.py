"""How expressive a representation is, measured in seconds with no RL: reach, eta response, reconstruction.

- reach: actions decoded from uniform latent actions at dataset states (mean |a|, share of |a| above
  0.8), beside the same numbers for the data, and the spread of the decoded sequences over latent
  actions at one state (the std per action element, averaged; 0 = the latent no longer steers).
- eta response: the transition scale eta of the decoded sequences as a_eta sweeps [-1, 1], beside
  the data's eta percentiles; a decoder that ignores eta gives a flat line.
- reconstruction: encode then decode (through the latent bounds, as a policy can reach it) held-out
  reference sequences; relative error = mean squared error / variance of the reference sequences
  (0 perfect, 1 as good as always decoding their mean). Families: the data's own windows, and,
  when the environment can be made, held-constant actions, bang-bang with random switch times and
  sinusoids of random frequency played from states of short random rollouts (`families.py`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import numpy as np

from marskit.data.windows import Windows, transition_scale

STRONG = 0.8  # |a| above this share of the bound counts as a strong push
ETA_GRID = 11  # a_eta values from -1 to 1
STATES = 128  # probe states for reach and eta response
LATENTS = 32  # uniform latent actions per probe state
HELD_OUT = 4096  # most held-out windows per reconstruction family


class Measurable(Protocol):
    """What the measurements use of a `Representation` (kept structural: no import cycle)."""

    artifact: Any
    model: Any

    @property
    def interval(self) -> int: ...
    @property
    def latent_dim(self) -> int: ...
    @property
    def action_low(self) -> np.ndarray: ...
    @property
    def action_high(self) -> np.ndarray: ...
    def encode(self, actions: Any, states: Any) -> Any: ...
    def decode(self, state: Any, latent_action: Any) -> Any: ...
    def check_compatible(self, obs_dim: int, act_dim: int, interval: int | None = None) -> None: ...


@dataclass(frozen=True)
class Reach:
    decoded_abs_action: float
    decoded_strong_share: float
    data_abs_action: float
    data_strong_share: float
    spread: float  # std over latent actions at one state, per element, averaged


@dataclass(frozen=True)
class EtaResponse:
    a_eta: list[float]
    decoded_eta: list[float]  # mean eta of the decoded sequences at each a_eta
    data_eta_percentiles: dict[str, float]  # p5, p50, p95 of the data windows' eta

    @property
    def range(self) -> float:
        return float(max(self.decoded_eta) - min(self.decoded_eta))

    @property
    def data_span(self) -> float:
        return self.data_eta_percentiles["p95"] - self.data_eta_percentiles["p5"]


@dataclass(frozen=True)
class Quality:
    """Every number `marskit inspect` reports; `headline()` is what pretraining records."""

    reach: Reach
    eta: EtaResponse
    reconstruction: dict[str, float]  # family -> relative error
    windows: int  # held-out windows measured
    replay: dict[str, float] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def headline(self) -> dict[str, float]:
        values = {
            "quality/reach_abs_action": self.reach.decoded_abs_action,
            "quality/reach_strong_share": self.reach.decoded_strong_share,
            "quality/data_abs_action": self.reach.data_abs_action,
            "quality/data_strong_share": self.reach.data_strong_share,
            "quality/spread": self.reach.spread,
            "quality/eta_range": self.eta.range,
            "quality/data_eta_span": self.eta.data_span,
        }
        values.update({f"quality/rel_error_{k}": v for k, v in self.reconstruction.items()})
        return {k: round(float(v), 6) for k, v in values.items()}

    def to_dict(self) -> dict[str, Any]:
        values = asdict(self)
        values["eta"]["range"] = self.eta.range
        values["eta"]["data_span"] = self.eta.data_span
        return values


def relative_error(decoded: np.ndarray, reference: np.ndarray) -> float:
    """MSE(decoded, reference) / mean per-element variance of the reference over its windows."""
    flat = reference.reshape(len(reference), -1).astype(np.float64)
    variance = float(flat.var(axis=0).mean())
    mse = float(np.square(decoded.reshape(len(reference), -1) - flat).mean())
    return mse / max(variance, 1e-12)


def project(rep: Measurable, actions: np.ndarray, states: np.ndarray) -> np.ndarray:
    """decode(s_t, encode(u, s_t..s_{t+c})): the closest sequence a latent action reaches."""
    latent = rep.encode(actions.astype(np.float32), states.astype(np.float32))
    return np.asarray(rep.decode(states[:, 0].astype(np.float32), latent))


def measure_reach(rep: Measurable, states: np.ndarray, data_actions: np.ndarray, seed: int) -> Reach:
    """Decode LATENTS uniform latent actions at each probe state; compare with the data's actions."""
    rng = np.random.default_rng(seed)
    n = len(states)
    latents = rng.uniform(-1.0, 1.0, (n * LATENTS, rep.latent_dim + 1)).astype(np.float32)
    decoded = np.asarray(rep.decode(np.repeat(states, LATENTS, axis=0), latents))
    half = (rep.action_high - rep.action_low) / 2
    centre = (rep.action_high + rep.action_low) / 2
    scaled, data = np.abs((decoded - centre) / half), np.abs((data_actions - centre) / half)
    per_state = decoded.reshape(n, LATENTS, -1)
    return Reach(
        decoded_abs_action=float(scaled.mean()),
        decoded_strong_share=float((scaled > STRONG).mean()),
        data_abs_action=float(data.mean()),
        data_strong_share=float((data > STRONG).mean()),
        spread=float(per_state.std(axis=1).mean()),
    )


def measure_eta(rep: Measurable, states: np.ndarray, data_eta: np.ndarray, seed: int) -> EtaResponse:
    """Mean eta of sequences decoded from uniform a_z at each a_eta of a grid over [-1, 1]."""
    rng = np.random.default_rng(seed + 1)
    grid = np.linspace(-1.0, 1.0, ETA_GRID)
    repeated = np.repeat(states, LATENTS, axis=0)
    a_z = rng.uniform(-1.0, 1.0, (len(repeated), rep.latent_dim)).astype(np.float32)
    decoded_eta = []
    for value in grid:
        latents = np.concatenate([a_z, np.full((len(a_z), 1), value, dtype=np.float32)], axis=1)
        decoded = np.asarray(rep.decode(repeated, latents))
        eta, _ = transition_scale(decoded, rep.action_low, rep.action_high)
        decoded_eta.append(float(eta.mean()))
    percentiles = {f"p{p}": float(np.percentile(data_eta, p)) for p in (5, 50, 95)}
    return EtaResponse([float(v) for v in grid], decoded_eta, percentiles)


def quality_from_windows(
    rep: Measurable,
    windows: Windows,
    seed: int = 0,
    families: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
) -> Quality:
    """Reach, eta response and reconstruction on `windows` (held-out data) and reference `families`.

    `families` maps a name to (actions (N, c, A), states (N, c + 1, O)) of reference sequences.
    """
    rng = np.random.default_rng(seed)
    probe = rng.choice(len(windows), size=min(STATES, len(windows)), replace=False)
    held = rng.choice(len(windows), size=min(HELD_OUT, len(windows)), replace=False)
    batch = windows.batch(np.sort(held))
    states = windows.batch(np.sort(probe)).states[:, 0]
    reach = measure_reach(rep, states, batch.actions, seed)
    eta = measure_eta(rep, states, batch.eta, seed)
    errors = {"data": relative_error(project(rep, batch.actions, batch.states), batch.actions)}
    for name, (actions, family_states) in (families or {}).items():
        errors[name] = relative_error(project(rep, actions, family_states), actions)
    return Quality(reach, eta, errors, windows=len(held))
