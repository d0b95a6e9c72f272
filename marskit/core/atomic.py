"""Atomic writes: a reader sees either the old state or the complete new one, never a half-written file."""

from __future__ import annotations

import contextlib
import glob
import os
import re
import shutil
import socket
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

STALE_SECONDS = 24 * 3600  # a staging folder this old is abandoned, whoever made it


@contextlib.contextmanager
def staging_dir(parent: Path, prefix: str = ".staging-") -> Iterator[Path]:
    """A temporary folder beside the final location (same filesystem, so a rename is atomic).

    It is removed if the block raises or if the caller did not rename it away. Its name records
    the writer (`PREFIXpid@host-XXXXXXXX`), so the next write cleans what a killed writer left
    (see `remove_stale_staging`). Call `respect_umask` on it before renaming it into place.
    """
    parent.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(parent, prefix)
    tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f"{prefix}{os.getpid()}@{_host()}-"))
    try:
        yield tmp
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def remove_stale_staging(parent: Path, prefix: str) -> list[Path]:
    """Remove staging folders under `parent` whose writer is gone; returns what was removed.

    A folder is stale when it was made on this host by a process that no longer runs, or when
    it is older than a day (a writer on another host sharing the store). A live writer's folder
    is never touched, so concurrent writers are safe.
    """
    pattern = re.compile(re.escape(prefix) + r"(\d+)@(.+)-[^-]+")
    removed = []
    for entry in parent.glob(f"{glob.escape(prefix)}*"):
        match = pattern.fullmatch(entry.name)
        try:
            age = time.time() - entry.lstat().st_mtime
        except OSError:
            continue
        dead = match is not None and match[2] == _host() and not _alive(int(match[1]))
        if entry.is_dir() and (dead or age > STALE_SECONDS):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


def respect_umask(tree: Path) -> None:
    """Give a staged tree the modes a plain mkdir/open would (the umask's), not mkdtemp's 0700.

    mkdtemp makes owner-only folders and safetensors writes owner-only files; a store shared
    by a group must be readable by it.
    """
    mask = os.umask(0)
    os.umask(mask)
    for path in [tree, *tree.rglob("*")]:
        if not path.is_symlink():
            os.chmod(path, (0o777 if path.is_dir() else 0o666) & ~mask)


def _host() -> str:
    return socket.gethostname().replace("/", "_") or "localhost"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # it exists, owned by someone else
    return True


def write_text_atomic(path: Path, text: str) -> None:
    """Write a small file so that a reader finds the old content or the complete new one."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def recover_dir(final: Path) -> None:
    """Finish a `replace_dir` cut between its two renames: bring the complete older copy back."""
    old = final.with_name(final.name + ".old")
    if not final.exists() and old.is_dir():
        os.rename(old, final)


def replace_dir(staged: Path, final: Path) -> None:
    """Swap a fully written folder into place over an older one (used for the latest checkpoint)."""
    old = final.with_name(final.name + ".old")
    if old.exists():
        shutil.rmtree(old)
    if final.exists():
        os.rename(final, old)
    respect_umask(staged)
    os.rename(staged, final)
    if old.exists():
        shutil.rmtree(old)
