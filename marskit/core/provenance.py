"""What made a run: the marskit version, the exact command line, and the commit of the code.

Recorded in every run folder's config.json, so a result in a batch job's output can be traced to
the code that produced it. The commit is read only when marskit itself runs from a git checkout
(an editable install); an installed wheel records None.
"""

from __future__ import annotations

import importlib.metadata
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

_PACKAGE = Path(__file__).resolve().parents[1]  # the marskit package folder


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(_PACKAGE), *args], capture_output=True, text=True, timeout=5, check=False
        )
    except (OSError, subprocess.SubprocessError):  # no git, or it hung
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_commit() -> dict[str, Any] | None:
    """`{"commit", "dirty"}` of the checkout marskit runs from, or None if it is not one."""
    top = _git("rev-parse", "--show-toplevel")
    if top is None or Path(top).resolve() / "marskit" != _PACKAGE:
        return None  # not a checkout, or a checkout of another project that marskit lies inside
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no")
    return None if commit is None else {"commit": commit, "dirty": bool(status)}


def run_provenance() -> dict[str, Any]:
    """The `code` entry of a run's config.json."""
    try:
        version = importlib.metadata.version("marskit")
    except importlib.metadata.PackageNotFoundError:  # run from a source tree that was never installed
        version = None
    return {"marskit_version": version, "command": shlex.join(sys.argv), "git": git_commit()}
