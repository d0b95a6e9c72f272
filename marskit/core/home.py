"""Where marskit keeps artifacts and runs: `MARSKIT_HOME`, default `~/.marskit`."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from marskit.errors import MarskitError


def marskit_home() -> Path:
    return Path(os.environ.get("MARSKIT_HOME", Path.home() / ".marskit")).expanduser()


def artifacts_root() -> Path:
    return marskit_home() / "artifacts"


def runs_root() -> Path:
    return marskit_home() / "runs"


def ensure_writable(folder: Path) -> Path:
    """Fail before any work starts when `folder` cannot be created or written."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise MarskitError(
            f"{folder} is not writable ({exc.strerror}); set MARSKIT_HOME to a writable folder"
        ) from None
    return folder
