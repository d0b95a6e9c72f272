"""Videos: one frame per executed environment step, observation frames marked, bad input refused."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from marskit import evaluate
from marskit.deploy.sb3 import save_actor_policy
from marskit.deploy.video import MARK, _backend_works, choose_gl_backend, record_video
from marskit.errors import CompatibilityError
from marskit.learners.networks import Actor, cpu_tensors
from marskit_cli.main import app


def pole_policy() -> str:
    """A frameskip policy whose episodes last a few steps (the pole falls), so rendering is cheap."""
    actor = cpu_tensors(Actor(4, 1, [16], torch.Generator().manual_seed(2)))
    artifact = save_actor_policy(
        actor, env_id="InvertedPendulum-v5", name="pole", method="frameskip", algo="td3", schedule="uniform:3"
    )
    return artifact.ref


@pytest.fixture
def pendulum_policy(monkeypatch) -> str:
    monkeypatch.setenv("MUJOCO_GL", "")  # chosen automatically below; restored after the test
    monkeypatch.setenv("PYOPENGL_PLATFORM", "")
    try:
        choose_gl_backend()
    except CompatibilityError as exc:
        pytest.skip(str(exc))
    return pole_policy()


def test_cli_gif_has_one_frame_per_step_and_marks_observations(tmp_path: Path, pendulum_policy: str) -> None:
    import imageio.v3 as iio

    out = tmp_path / "pole.gif"
    result = CliRunner().invoke(app, ["evaluate", pendulum_policy, "--episodes", "2", "--video", str(out)])
    assert result.exit_code == 0, result.output
    frames = iio.imread(out, index=None)
    steps = evaluate(pendulum_policy, episodes=2).lengths
    assert len(frames) == sum(steps) > 2
    corner = frames[:, 0, 0].astype(int)
    marked = np.abs(corner - MARK).max(axis=1) < 40
    assert marked[steps[0] - 1] and marked[-1]  # the last step of an episode delivers an observation
    assert 2 <= marked.sum() < len(frames)


def test_mp4_frame_count_is_the_executed_steps(tmp_path: Path, pendulum_policy: str) -> None:
    import imageio_ffmpeg

    result = record_video(pendulum_policy, tmp_path / "pole.mp4", episodes=1, size=64)
    assert result.frames == sum(result.lengths) == evaluate(pendulum_policy, episodes=1).lengths[0]
    assert result.returns == pytest.approx(evaluate(pendulum_policy, episodes=1).returns)
    assert imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "pole.mp4"))[0] == result.frames


def test_bad_video_requests_are_one_line(tmp_path: Path, pendulum_policy: str, monkeypatch) -> None:
    runner = CliRunner()
    for bad in (tmp_path / "x.avi", tmp_path / "missing" / "x.gif"):
        result = runner.invoke(app, ["evaluate", pendulum_policy, "--episodes", "1", "--video", str(bad)])
        assert result.exit_code == 2 and len(result.output.strip().splitlines()) == 1, result.output
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # as if the extra were not installed
    result = runner.invoke(app, ["evaluate", pendulum_policy, "--video", str(tmp_path / "x.mp4")])
    assert result.exit_code == 2 and "marskit[video]" in result.output
    assert not list(tmp_path.glob("*.mp4")) and not list(tmp_path.glob(".*"))


def test_no_headless_opengl_is_one_line_naming_what_to_install(tmp_path: Path, monkeypatch) -> None:
    ref = pole_policy()
    monkeypatch.setenv("MUJOCO_GL", "")
    monkeypatch.setattr(sys, "executable", str(tmp_path / "no-python"))  # every backend probe fails
    _backend_works.cache_clear()
    try:
        result = CliRunner().invoke(
            app, ["evaluate", ref, "--episodes", "1", "--video", str(tmp_path / "x.gif")]
        )
    finally:
        _backend_works.cache_clear()
    assert result.exit_code == 1 and "libegl1" in result.output and "libosmesa6" in result.output
    assert len(result.output.strip().splitlines()) == 1 and result.output.startswith("marskit: error:")
    assert not list(tmp_path.glob("*.gif"))
