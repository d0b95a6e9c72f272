"""Minari dataset ids (`namespace/name-vN`): validation, the local store, and the next free version."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from minari.storage.datasets_root_dir import get_dataset_path

from marskit.errors import ConfigError, DatasetError

# Minari's own grammar, with the version made mandatory: an id without one cannot be loaded back.
_ID = re.compile(r"^(?:(?P<namespace>[-_\w][-_\w/]*[-_\w]+)/)?(?P<name>[-_\w]+?)-v(?P<version>\d+)$")


def store_root() -> Path:
    """Minari's store: MINARI_DATASETS_PATH, or ~/.minari/datasets (created if missing)."""
    configured = os.environ.get("MINARI_DATASETS_PATH")
    if configured and Path(configured).expanduser().exists() and not Path(configured).expanduser().is_dir():
        raise ConfigError(
            f"MINARI_DATASETS_PATH={configured} is not a folder; point it at a folder for datasets"
        )
    try:
        return get_dataset_path()
    except OSError as exc:
        raise DatasetError(
            f"Minari's store cannot be created ({exc}); set MINARI_DATASETS_PATH to a writable folder"
        ) from None


def require_writable_store() -> Path:
    """Fail before any collecting or importing when the store cannot take a new dataset."""
    root = store_root()
    try:
        with tempfile.NamedTemporaryFile(dir=root, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise DatasetError(
            f"Minari's store {root} is not writable ({exc.strerror}); set MINARI_DATASETS_PATH to a "
            "writable folder"
        ) from None
    return root


def parse_id(dataset_id: str) -> tuple[str | None, str, int]:
    """(namespace, name, version) of `dataset_id`, or a DatasetError that shows the expected form."""
    match = _ID.fullmatch(dataset_id)
    if not match:
        raise DatasetError(
            f"malformed dataset id {dataset_id!r}: use namespace/name-vN, e.g. marskit/hopper-random-v0"
        )
    return match["namespace"], match["name"], int(match["version"])


def dataset_folder(dataset_id: str) -> Path:
    return store_root() / dataset_id


def exists(dataset_id: str) -> bool:
    return (dataset_folder(dataset_id) / "data").exists()


def next_free_id(dataset_id: str) -> str:
    """The same namespace and name with the lowest version above every local one."""
    namespace, name, version = parse_id(dataset_id)
    prefix = f"{namespace}/{name}" if namespace else name
    parent = dataset_folder(prefix).parent
    taken = [version]
    if parent.is_dir():
        pattern = re.compile(rf"^{re.escape(Path(prefix).name)}-v(\d+)$")
        taken += [int(m[1]) for p in parent.iterdir() if (m := pattern.match(p.name))]
    return f"{prefix}-v{max(taken) + 1}"


def require_free(dataset_id: str) -> None:
    """Datasets are immutable: refuse an id that exists and name the next free one (or a store that
    cannot take it)."""
    parse_id(dataset_id)
    require_writable_store()
    if dataset_folder(dataset_id).exists():
        raise DatasetError(
            f"dataset {dataset_id} already exists and is never overwritten; "
            f"use --dataset-id {next_free_id(dataset_id)}"
        )
