"""Atomic single-file writes for exported modules and videos."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def staged_file(final: Path) -> Iterator[Path]:
    """A temporary file beside `final` with its suffix (same folder, so `os.replace` is atomic).

    The caller writes it and renames it onto `final`; if the block raises it is removed, so a
    failed or interrupted write leaves no half-written file behind.
    """
    fd, name = tempfile.mkstemp(dir=final.parent, prefix=f".{final.stem}.", suffix=final.suffix)
    os.close(fd)
    path = Path(name)
    try:
        yield path
    finally:
        path.unlink(missing_ok=True)
