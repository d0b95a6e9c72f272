"""Videos of a policy under fragmentary interaction: one frame per environment step.

Frames are captured inside the executor (a wrapper beneath `FragmentaryInteraction`), so the video
shows every step the executor played open-loop, not one frame per decision. A frame on which a new
observation reached the controller gets an orange border and "obs" in its caption; the caption
also carries the episode, the step and the return so far. Episode i resets with seed `seed + i`,
as in `marskit evaluate`, so the returns are the same as there.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from marskit.core.device import resolve_device
from marskit.deploy.files import staged_file
from marskit.envs import FragmentaryInteraction, make_env, parse_schedule
from marskit.errors import CompatibilityError, ConfigError
from marskit.finetune.policy import load_policy

SUFFIXES = (".mp4", ".gif")
GIF_FPS = 50  # GIF frame delays are whole hundredths of a second, and viewers slow faster ones
MARK = np.array([255, 140, 0], dtype=np.uint8)  # the border colour of an observation frame
_GL_HINT = (
    "no headless OpenGL for MuJoCo: install EGL (apt-get install libegl1, with a GPU driver) or "
    "OSMesa (apt-get install libosmesa6), or set MUJOCO_GL to a backend that works here"
)


@dataclass(frozen=True)
class VideoResult:
    path: Path
    frames: int  # == the environment steps executed in all recorded episodes
    returns: list[float]
    lengths: list[int]
    decisions: int


class FrameRecorder(gym.Wrapper):
    """Renders after every environment step; the executor above it never sees the frames."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.frames: list[np.ndarray] = []

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        result = self.env.step(action)
        frame = self.env.render()
        if not isinstance(frame, np.ndarray) or frame.ndim != 3:
            raise CompatibilityError(
                f"{self.env.spec.id if self.env.spec else 'the env'} renders no rgb frames"
            )
        self.frames.append(frame[..., :3])
        return result


def choose_gl_backend() -> str:
    """MUJOCO_GL as set, else the first of egl, osmesa that can make a context here (set for later)."""
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    for backend in ("egl", "osmesa"):
        if _backend_works(backend):
            os.environ["MUJOCO_GL"] = backend
            os.environ.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    raise CompatibilityError(_GL_HINT)


@functools.cache
def _backend_works(backend: str) -> bool:
    """Try the backend in a child process (a failed GL import cannot be undone in this one), once."""
    code = f"from mujoco.{backend} import GLContext; c = GLContext(16, 16); c.make_current(); c.free()"
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


def record_video(
    ref: str | Path,
    out: str | Path,
    *,
    episodes: int = 1,
    schedule: str | None = None,
    seed: int = 10_000,
    size: int = 480,
    max_episode_steps: int | None = None,
    device: str = "cpu",
) -> VideoResult:
    """Play `episodes` episodes of policy `ref` and write them to `out` (.mp4 or .gif), atomically.

    `max_episode_steps` truncates each episode earlier than the env's own limit (a short clip).
    """
    out = check_video_path(Path(out))
    suffix = out.suffix.lower()
    imageio = _require_imageio(suffix)
    choose_gl_backend()
    policy = load_policy(ref, device=resolve_device(device))
    recorder = FrameRecorder(_render_env(policy.environment["id"], size, max_episode_steps))
    spec = schedule or policy.schedule or "constant:1"
    frag = FragmentaryInteraction(recorder, parse_schedule(spec), policy.sequence_length)
    frames: list[np.ndarray] = []
    returns, lengths, decisions = [], [], 0
    for episode in range(episodes):
        before = len(frames)
        total, made = _play_episode(frag, recorder, policy, seed + episode, episode, frames)
        returns.append(total)
        lengths.append(len(frames) - before)
        decisions += made
    frag.close()
    fps = GIF_FPS if suffix == ".gif" else int(recorder.metadata.get("render_fps", 30))
    with staged_file(out) as tmp:
        if suffix == ".mp4":
            imageio.mimwrite(tmp, frames, fps=fps, macro_block_size=1)
        else:
            _write_gif(tmp, frames)
        os.replace(tmp, out)
    return VideoResult(out, len(frames), returns, lengths, decisions)


def _play_episode(
    frag: FragmentaryInteraction,
    recorder: FrameRecorder,
    policy: Any,
    seed: int,
    episode: int,
    frames: list[np.ndarray],
) -> tuple[float, int]:
    """One episode: every step's frame annotated and appended; returns (return, decisions)."""
    obs, _ = frag.reset(seed=seed)
    env_id = policy.environment["id"]
    total, decisions, done = 0.0, 0, False
    while not done:
        recorder.frames.clear()
        obs, _, terminated, truncated, info = frag.step(policy.act(obs))
        for i, frame in enumerate(recorder.frames):
            total += float(info["step_rewards"][i])
            caption = f"{env_id} {policy.method} ep {episode + 1} t {len(frames) + 1} R {total:.1f}"
            frames.append(_annotate(frame, caption, arrived=i == info["executed_steps"] - 1))
        decisions += 1
        done = terminated or truncated
    return total, decisions


def _render_env(env_id: str, size: int, max_episode_steps: int | None) -> gym.Env:
    limit = {} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}
    try:
        return make_env(env_id, render_mode="rgb_array", width=size, height=size, **limit)
    except TypeError:  # an env that takes no frame size renders at its own
        try:
            return make_env(env_id, render_mode="rgb_array", **limit)
        except TypeError as exc:
            raise CompatibilityError(f"{env_id} cannot render rgb frames: {exc}") from None


def _annotate(frame: np.ndarray, caption: str, arrived: bool) -> np.ndarray:
    """The caption in a dark strip at the bottom; an orange border when an observation arrived."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(np.ascontiguousarray(frame))
    draw = ImageDraw.Draw(image)
    h, w = frame.shape[:2]
    strip = max(12, h // 16)
    draw.rectangle((0, h - strip, w, h), fill=(0, 0, 0))
    draw.text((3, h - strip), caption + ("  obs" if arrived else ""), fill=(255, 255, 255))
    annotated = np.asarray(image).copy()
    if arrived:
        b = max(2, min(h, w) // 60)
        annotated[:b], annotated[-b:], annotated[:, :b], annotated[:, -b:] = MARK, MARK, MARK, MARK
    return annotated


def _write_gif(path: Path, frames: list[np.ndarray]) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    # every frame kept (no merging of equal ones), so the frame count is the step count
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=1000 // GIF_FPS, loop=0, optimize=False
    )


def check_video_path(out: Path) -> Path:
    """Refuse a suffix other than .mp4/.gif, a missing folder, a folder as the file, a missing extra."""
    if out.suffix.lower() not in SUFFIXES:
        raise ConfigError(f"a video must end in .mp4 or .gif, got {out.name!r}")
    if not out.parent.is_dir():
        raise ConfigError(f"the folder {str(out.parent)!r} does not exist or is a file")
    if out.is_dir():
        raise ConfigError(f"{str(out)!r} is a folder; give a file name for --video")
    _require_imageio(out.suffix.lower())
    return out


def _require_imageio(suffix: str) -> Any:
    try:
        import imageio.v2 as imageio
        import PIL  # noqa: F401

        if suffix == ".mp4":
            import imageio_ffmpeg  # noqa: F401
    except ImportError as exc:
        raise ConfigError(
            f"videos need the 'video' extra ({exc.name} is missing): pip install 'marskit[video]'"
        ) from None
    return imageio
