"""Export a policy artifact as one self-contained TorchScript or ONNX module.

The module maps observations (B, obs_dim) float32 to the action sequences (B, c, act_dim) that
`load_policy(ref).act` returns: the actor, the latent bounds and the decoder (MARS) or the affine
map onto the action box (baselines) are all inside, so a controller needs only torch or
onnxruntime. A sidecar JSON (FILE + ".json"; for ONNX also the model's metadata_props) says which
environment, interval, schedule and action bounds it is for, and which artifact it came from.
"""

from __future__ import annotations

import copy
import io
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from marskit.artifacts import Artifact, ArtifactStore
from marskit.deploy.files import staged_file
from marskit.errors import CompatibilityError, ConfigError
from marskit.finetune.policy import load_policy
from marskit.representation import Representation
from marskit.version import __version__

FORMATS = ("torchscript", "onnx")
SIDECAR_FORMAT = "marskit.exported_policy"
TOLERANCE = 1e-5  # the largest |exported - policy.act| an export may show on its probe batch
_EXTRA_FILE = "marskit.json"  # the sidecar, also stored inside a TorchScript file


class SequenceModule(nn.Module):
    """obs (B, obs_dim) -> (B, c, act_dim): the actor, then the method's map onto sequences.

    The same arithmetic as `Policy.act` (and `Representation.decode_tensor` for MARS), in torch.
    """

    def __init__(self, policy: Any) -> None:
        super().__init__()
        self.method = str(policy.method)
        self.sequence_length = int(policy.sequence_length)
        self.act_dim = len(policy.action_low)
        self.actor = copy.deepcopy(policy.actor).cpu().eval()
        low = torch.as_tensor(policy.action_low, dtype=torch.float32)
        high = torch.as_tensor(policy.action_high, dtype=torch.float32)
        if self.method == "advance":
            low, high = low.repeat(self.sequence_length), high.repeat(self.sequence_length)
        self.register_buffer("low", low)
        self.register_buffer("high", high)
        self.decoder: nn.Module | None = None
        if self.method == "mars":
            if policy.representation is None:
                raise CompatibilityError("a MARS policy without its representation cannot be exported")
            self.decoder = copy.deepcopy(policy.representation.model).cpu().eval()
        self.requires_grad_(False)  # a controller calls it without torch.no_grad()

    def forward(self, obs: Tensor) -> Tensor:
        action = self.actor(obs)
        if self.decoder is not None:
            return Representation(self.decoder).decode_tensor(obs, action)  # type: ignore[arg-type]
        box = self.low + (action + 1.0) * 0.5 * (self.high - self.low)
        if self.method == "advance":
            return box.reshape(-1, self.sequence_length, self.act_dim)
        return box.unsqueeze(1).expand(-1, self.sequence_length, -1)  # frameskip and ideal


@dataclass(frozen=True)
class ExportResult:
    """Where the module and its sidecar went, and how closely the module matches `policy.act`."""

    path: Path
    sidecar: Path
    format: str
    max_abs_diff: float
    metadata: dict[str, Any]


def check_output(out: Path, force: bool = False) -> Path:
    """Refuse an output path whose folder is missing or a file, or that exists (unless `force`)."""
    out = Path(out)
    parent = out.parent
    if not parent.exists():
        raise ConfigError(f"the folder {str(parent)!r} does not exist; create it first")
    if not parent.is_dir():
        raise ConfigError(f"{str(parent)!r} is a file, not a folder; choose another --out")
    for path in (out, sidecar_path(out)):
        if path.is_dir():
            raise ConfigError(f"{str(path)!r} is a folder; give a file name for --out")
        if path.exists() and not force:
            raise ConfigError(f"{str(path)!r} exists; choose another --out or pass --force")
    return out


def sidecar_path(out: Path) -> Path:
    return Path(f"{out}.json")


def export_policy(ref: str | Path, fmt: str, out: str | Path, *, force: bool = False) -> ExportResult:
    """Write policy `ref` as a `fmt` module at `out` with its sidecar; both atomically."""
    if fmt not in FORMATS:
        raise ConfigError(f"unknown export format {fmt!r}; choose torchscript or onnx")
    out = check_output(Path(out), force)
    if fmt == "onnx":
        _require_onnx()
    artifact = ArtifactStore().load(ref, kind="policy")
    policy = load_policy(artifact.path)
    module = SequenceModule(policy).eval()
    probe = _probe(policy)
    metadata = describe(policy, artifact, fmt)
    writer = _write_torchscript if fmt == "torchscript" else _write_onnx
    run = _run_torchscript if fmt == "torchscript" else _run_onnx
    text = json.dumps(metadata, indent=2) + "\n"
    with staged_file(out) as module_tmp, staged_file(sidecar_path(out)) as sidecar_tmp:
        writer(module, probe, module_tmp, metadata)
        diff = float(np.max(np.abs(run(module_tmp, probe) - policy.act(probe))))
        if not diff <= TOLERANCE:
            raise CompatibilityError(
                f"the exported module differs from policy.act by {diff:.2e} (> {TOLERANCE:g}); "
                "nothing was written"
            )
        sidecar_tmp.write_text(text)
        os.replace(sidecar_tmp, sidecar_path(out))
        os.replace(module_tmp, out)
    return ExportResult(out, sidecar_path(out), fmt, diff, metadata)


def describe(policy: Any, artifact: Artifact, fmt: str) -> dict[str, Any]:
    """The sidecar: what the module is for and where it came from."""
    environment = artifact.manifest["environment"]
    c, act_dim, obs_dim = policy.sequence_length, len(policy.action_low), int(environment["obs_dim"])
    return {
        "format": SIDECAR_FORMAT,
        "format_version": 1,
        "module_format": fmt,
        "method": policy.method,
        "env_id": environment["id"],
        "interval": c,
        "schedule": policy.schedule,
        "exhausted": "hold",
        "action_low": np.asarray(policy.action_low, dtype=float).tolist(),
        "action_high": np.asarray(policy.action_high, dtype=float).tolist(),
        "input": {"name": "obs", "shape": ["batch", obs_dim], "dtype": "float32"},
        "output": {"name": "actions", "shape": ["batch", c, act_dim], "dtype": "float32"},
        "marskit_version": __version__,
        "source": artifact.as_parent(),
    }


def _probe(policy: Any) -> np.ndarray:
    """A fixed batch of observations to trace with and to check the export on."""
    obs_dim = next(p for p in policy.actor.parameters() if p.dim() == 2).shape[1]
    return np.random.default_rng(0).normal(size=(16, obs_dim)).astype(np.float32)


def _write_torchscript(module: nn.Module, probe: np.ndarray, path: Path, metadata: dict) -> None:
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        traced = torch.jit.trace(module, torch.as_tensor(probe[:2]), check_trace=False)
        # frozen: weights become constants and are folded, a few microseconds less per decision
        traced = torch.jit.freeze(traced.eval())
    buffer = io.BytesIO()  # not the temporary path: the archive would record its random name
    torch.jit.save(traced, buffer, _extra_files={_EXTRA_FILE: json.dumps(metadata)})
    path.write_bytes(buffer.getvalue())


def _run_torchscript(path: Path, obs: np.ndarray) -> np.ndarray:
    loaded = torch.jit.load(str(path))
    with torch.no_grad():
        return loaded(torch.as_tensor(obs)).numpy()


def _write_onnx(module: nn.Module, probe: np.ndarray, path: Path, metadata: dict) -> None:
    import onnx

    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript-based exporter is deterministic but warns
        torch.onnx.export(
            module,
            (torch.as_tensor(probe[:2]),),
            str(path),
            dynamo=False,
            input_names=["obs"],
            output_names=["actions"],
            dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}},
            opset_version=17,
        )
    model = onnx.load(str(path))
    for key, value in metadata.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value if isinstance(value, str) else json.dumps(value)
    onnx.save(model, str(path))


def _run_onnx(path: Path, obs: np.ndarray) -> np.ndarray:
    import onnxruntime

    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    return session.run(None, {"obs": obs})[0]


def _require_onnx() -> None:
    try:
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError as exc:
        raise ConfigError(
            f"ONNX export needs the 'export' extra ({exc.name} is missing): pip install 'marskit[export]'"
        ) from None
