"""The tiny committed Hopper-v5 sample dataset (datasets/sample/) used by tests and the quick start."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from minari.namespace import create_namespace, list_local_namespaces

from marskit.artifacts.hashing import folder_fingerprint
from marskit.data import ids
from marskit.errors import DatasetError

SAMPLE_PATH = Path(__file__).resolve().parents[2] / "datasets" / "sample"
SAMPLE_STEPS = 4000  # as documented in datasets/README.md


def sample_id(path: Path = SAMPLE_PATH) -> str:
    """The Minari id recorded in the sample's metadata (its id in the store once installed)."""
    try:
        return str(json.loads((path / "data" / "metadata.json").read_text())["dataset_id"])
    except (OSError, ValueError, KeyError):
        raise DatasetError(f"the sample dataset is missing or damaged at {path}") from None


def install_sample(path: Path = SAMPLE_PATH) -> str:
    """Copy the sample into Minari's store under its own id (idempotent) and return the id.

    Minari checks that a dataset's folder matches the id in its metadata, so the id is not a choice.
    """
    dataset_id = sample_id(path)
    target = ids.dataset_folder(dataset_id)
    if target.exists():
        if folder_fingerprint(target) != folder_fingerprint(path):
            raise DatasetError(
                f"{dataset_id} in the Minari store differs from the committed sample; "
                f"remove {target} to reinstall it"
            )
        return dataset_id
    namespace = ids.parse_id(dataset_id)[0]
    if namespace is not None and namespace not in list_local_namespaces():
        create_namespace(namespace)
    target.parent.mkdir(parents=True, exist_ok=True)
    staged = target.with_name(f".{target.name}.installing")
    shutil.rmtree(staged, ignore_errors=True)
    shutil.copytree(path, staged)
    staged.rename(target)
    return dataset_id
