"""Where marskit keeps artifacts and runs: `MARSKIT_HOME`, default `~/.marskit`."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from marskit.errors import ConfigError, MarskitError


def marskit_home() -> Path:
    """The store's folder; one that exists as something other than a folder is refused, not hidden."""
    home = Path(os.environ.get("MARSKIT_HOME", Path.home() / ".marskit")).expanduser()
    if home.exists() and not home.is_dir():
        raise ConfigError(f"MARSKIT_HOME={home} is not a folder; point MARSKIT_HOME at a folder")
    return home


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
