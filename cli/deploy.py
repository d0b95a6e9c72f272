"""`marskit export`: a policy as one TorchScript or ONNX module for a controller without marskit."""

from __future__ import annotations

from pathlib import Path

import typer

from marskit.deploy.export import FORMATS, check_output, export_policy
from marskit.deploy.video import check_video_path, choose_gl_backend, record_video
from marskit.errors import ConfigError
from marskit_cli.common import console, show_path


def _format(value: str) -> str:
    if value not in FORMATS:
        raise typer.BadParameter(f"{value!r} is not torchscript or onnx")
    return value


def export_command(
    ref: str = typer.Argument(..., help="Policy ref (NAME, NAME:vK, or a folder)."),
    fmt: str = typer.Option(
        ...,
        "--format",
        help="torchscript (loads with torch alone) or onnx (with onnxruntime; the export extra).",
        callback=_format,
    ),
    out: Path = typer.Option(..., "--out", help="The module file; its sidecar is written to FILE.json."),
    force: bool = typer.Option(False, "--force", help="Replace FILE and FILE.json if they exist."),
) -> None:
    """Export a policy: observations (B, obs_dim) -> action sequences (B, c, act_dim), as policy.act."""
    try:
        check_output(out, force)
    except ConfigError as exc:
        raise typer.BadParameter(str(exc), param_hint="--out") from None
    result = export_policy(ref, fmt, out, force=force)
    meta = result.metadata
    console.print(
        f"exported [bold]{meta['source']['ref']}[/bold] ({meta['method']}, {meta['env_id']}, "
        f"interval {meta['interval']}) as {fmt}; max |module - policy.act| {result.max_abs_diff:.1e}"
    )
    show_path("module", result.path)
    show_path("sidecar", result.sidecar)


def check_video(path: Path) -> None:
    """Refuse a bad --video path (exit 2) or a machine that cannot render (exit 1) before any episode."""
    try:
        check_video_path(path)
    except ConfigError as exc:
        raise typer.BadParameter(str(exc), param_hint="--video") from None
    choose_gl_backend()


def video_command(
    ref: str, path: Path, *, episodes: int, schedule: str | None, seed: int, device: str
) -> None:
    """The `--video` part of `marskit evaluate`."""
    with console.status(f"recording {episodes} episode(s) to {path}"):
        result = record_video(ref, path, episodes=episodes, schedule=schedule, seed=seed, device=device)
    returns = ", ".join(f"{r:.1f}" for r in result.returns)
    console.print(
        f"video: {result.frames} frames (one per env step), {result.decisions} decisions "
        f"(orange border: an observation arrived), returns {returns}"
    )
    show_path("video", result.path)
