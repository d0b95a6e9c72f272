"""Exported modules load with torch or onnxruntime alone and act exactly as `load_policy(ref).act`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from marskit import load_policy
from marskit.deploy.export import export_policy
from marskit_cli.main import app

from .helpers import ACT_DIM, INTERVAL, OBS_DIM, stored_policy, stored_representation

# Runs in a fresh interpreter where marskit cannot be imported: what a controller has.
LOADER = r"""
import json, sys
sys.modules["marskit"] = None
sys.modules["marskit_cli"] = None
try:
    import marskit
except ImportError:
    pass
else:
    raise SystemExit("marskit was importable")
import numpy as np, onnxruntime, torch
obs = np.load(sys.argv[1])
out = {}
for path in sys.argv[2:]:
    if path.endswith(".pt"):
        extra = {"marskit.json": ""}
        module = torch.jit.load(path, _extra_files=extra)
        run = lambda x: module(torch.as_tensor(x)).numpy()
        meta = json.loads(extra["marskit.json"])
    else:
        session = onnxruntime.InferenceSession(path, providers=["CPUExecutionProvider"])
        run = lambda x: session.run(None, {"obs": x})[0]
        meta = session.get_modelmeta().custom_metadata_map
    np.save(path + ".b64.npy", run(obs))
    np.save(path + ".b1.npy", run(obs[:1]))
    out[path] = {"env_id": meta["env_id"], "interval": int(meta["interval"])}
print(json.dumps(out))
"""

CASES = [("mars", False), ("frameskip", False), ("advance", False), ("ideal", False), ("frameskip", True)]


@pytest.mark.slow
def test_every_method_exports_and_matches_act_without_marskit(tmp_path: Path) -> None:
    rep = stored_representation()
    obs = np.random.default_rng(5).normal(size=(64, OBS_DIM)).astype(np.float32)
    np.save(tmp_path / "obs.npy", obs)
    expected, files = {}, []
    for method, gaussian in CASES:
        artifact = stored_policy(method, rep, gaussian)
        for fmt, suffix in (("torchscript", "pt"), ("onnx", "onnx")):
            path = tmp_path / f"{method}-{gaussian}.{suffix}"
            result = export_policy(artifact.ref, fmt, path)
            sidecar = json.loads(Path(f"{path}.json").read_text())
            assert sidecar == result.metadata
            assert sidecar["source"]["manifest_sha256"] == artifact.as_parent()["manifest_sha256"]
            assert sidecar["source"]["ref"] == artifact.ref and sidecar["env_id"] == "Hopper-v5"
            assert sidecar["schedule"] == (None if method == "ideal" else "uniform:4")
            assert sidecar["action_low"] == [-1.0] * ACT_DIM
            expected[str(path)] = load_policy(artifact.ref).act(obs)
            files.append(str(path))
    done = subprocess.run(
        [sys.executable, "-c", LOADER, str(tmp_path / "obs.npy"), *files],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    meta = json.loads(done.stdout)
    for path, want in expected.items():
        c = 1 if "ideal" in path else INTERVAL
        assert want.shape == (64, c, ACT_DIM)
        assert meta[path] == {"env_id": "Hopper-v5", "interval": c}
        np.testing.assert_allclose(np.load(path + ".b64.npy"), want, rtol=0, atol=1e-5)
        np.testing.assert_allclose(np.load(path + ".b1.npy"), want[:1], rtol=0, atol=1e-5)


def test_bad_input_is_one_line_and_writes_nothing(tmp_path: Path) -> None:
    rep = stored_representation()
    policy = stored_policy("frameskip").ref
    (tmp_path / "a-file").write_text("x")
    runner = CliRunner()
    cases = [
        ([rep, "--format", "onnx", "--out", str(tmp_path / "m.onnx")], 1),  # not a policy
        ([policy, "--format", "tflite", "--out", str(tmp_path / "m.onnx")], 2),
        ([policy, "--format", "onnx", "--out", str(tmp_path / "a-file" / "m.onnx")], 2),
        ([policy, "--format", "onnx", "--out", str(tmp_path / "missing" / "m.onnx")], 2),
        ([policy, "--format", "onnx", "--out", str(tmp_path / "a-file")], 2),  # exists
    ]
    for args, code in cases:
        result = runner.invoke(app, ["export", *args])
        assert result.exit_code == code, (args, result.output)
        assert len(result.output.strip().splitlines()) == 1 and "Traceback" not in result.output
    assert {p.name for p in tmp_path.iterdir()} <= {"a-file", "marskit-home", "minari"}
    ok = runner.invoke(app, ["export", policy, "--format", "torchscript", "--out", str(tmp_path / "m.pt")])
    assert ok.exit_code == 0, ok.output
    again = runner.invoke(app, ["export", policy, "--format", "torchscript", "--out", str(tmp_path / "m.pt")])
    assert again.exit_code == 2 and "--force" in again.output
    forced = [policy, "--format", "torchscript", "--out", str(tmp_path / "m.pt"), "--force"]
    assert runner.invoke(app, ["export", *forced]).exit_code == 0
    first = export_policy(policy, "onnx", tmp_path / "a.onnx")
    second = export_policy(policy, "onnx", tmp_path / "b.onnx")
    assert first.path.read_bytes() == second.path.read_bytes()  # the same policy, the same bytes


def test_onnx_export_without_the_extra_says_what_to_install(tmp_path: Path, monkeypatch) -> None:
    policy = stored_policy("frameskip").ref
    monkeypatch.setitem(sys.modules, "onnxruntime", None)  # as if the extra were not installed
    result = CliRunner().invoke(
        app, ["export", policy, "--format", "onnx", "--out", str(tmp_path / "m.onnx")]
    )
    assert result.exit_code == 1
    assert "pip install 'marskit[export]'" in result.output
    assert not (tmp_path / "m.onnx").exists()


def test_the_controller_and_executor_loop_in_deploy_md_runs(tmp_path: Path, monkeypatch) -> None:
    text = (Path(__file__).resolve().parents[2] / "docs" / "deploy.md").read_text()
    loop = next(b for b in text.split("```python\n")[1:] if "def executor" in b).split("```")[0]
    export_policy(stored_policy("advance").ref, "torchscript", tmp_path / "mars-hopper.pt")
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(loop, "deploy.md", "exec"), scope)
    assert scope["done"] and scope["obs"].shape == (OBS_DIM,)
