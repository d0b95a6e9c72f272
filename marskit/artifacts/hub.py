"""Hugging Face Hub round trips: push an artifact folder to a model repository, pull one back.

A Hub repository of an artifact holds exactly the artifact's files (manifest.json, config.json,
model.safetensors, README.md); a snapshot adds `.gitattributes`, `.cache/` and `.huggingface/`,
which verification ignores. A pull verifies every hash, then imports the files into the local
store at `NAME/vK` with the manifest's own name and version, byte for byte: the manifest hash that
a child artifact records for its parent stays valid on every machine.

`huggingface_hub` is the optional extra `marskit[hub]`; `api` and `download` can be injected
(tests pass local stand-ins, so no test needs the network).
"""

from __future__ import annotations

import logging
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from marskit.artifacts.manifest import MANIFEST, read_manifest, verify_files
from marskit.artifacts.store import Artifact, ArtifactStore, check_name
from marskit.core.atomic import staging_dir
from marskit.core.extras import require
from marskit.errors import ArtifactError

log = logging.getLogger(__name__)

Download = Callable[[str, str | None], Path]
"""`download(repo_id, revision)` -> the local folder of a snapshot of that repository."""


def upload_plan(artifact: Artifact) -> list[str]:
    """The files a push uploads: the manifest and every file it lists, nothing else."""
    return sorted([MANIFEST, *artifact.manifest["files"]])


def push(
    ref: str | Path,
    repo_id: str,
    *,
    private: bool = False,
    revision: str | None = None,
    store: ArtifactStore | None = None,
    api: Any = None,
) -> str:
    """Upload the verified artifact `ref` to the Hub model repository `repo_id`; returns its URL."""
    artifact = (store or ArtifactStore()).load(ref)  # never push a damaged artifact
    if api is None:
        api = require("huggingface_hub", "marskit artifacts push").HfApi()
    api.create_repo(repo_id=repo_id, repo_type="model", exist_ok=True, private=private)
    if revision is not None:
        api.create_branch(repo_id=repo_id, branch=revision, repo_type="model", exist_ok=True)
    api.upload_folder(
        repo_id=repo_id,
        repo_type="model",
        folder_path=str(artifact.path),
        allow_patterns=upload_plan(artifact),
        revision=revision,
        commit_message=f"marskit {artifact.kind} {artifact.ref}",
    )
    log.info("pushed %s to %s", artifact.ref, repo_id)
    return f"https://huggingface.co/{repo_id}"


def hub_download(repo_id: str, revision: str | None) -> Path:
    """A snapshot of the model repository through huggingface_hub (cached under HF_HOME)."""
    hub = require("huggingface_hub", "marskit artifacts pull")
    try:
        return Path(hub.snapshot_download(repo_id=repo_id, repo_type="model", revision=revision))
    except Exception as exc:  # network, auth, unknown repo: one line
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ArtifactError(f"could not download {repo_id} from the Hub ({first})") from None


def pull(
    repo_id: str,
    *,
    revision: str | None = None,
    store: ArtifactStore | None = None,
    download: Download | None = None,
) -> tuple[Artifact, bool]:
    """Download `repo_id`, verify it and import it; returns the artifact and whether it was new."""
    snapshot = (download or hub_download)(repo_id, revision)
    return import_folder(snapshot, store or ArtifactStore())


def import_folder(source: Path, store: ArtifactStore) -> tuple[Artifact, bool]:
    """Copy a verified artifact folder into `store` as `NAME/vK` (K from its manifest).

    The same version already there (same manifest hash) is a no-op; a different one under the
    same ref is refused, since versions are immutable.
    """
    manifest = read_manifest(source)
    verify_files(source, manifest)
    name, version = manifest["name"], int(manifest["version"])
    check_name(name)
    final = store.root / name / f"v{version}"
    if final.exists():
        existing = store.load(final)
        if existing.manifest["manifest_sha256"] == manifest["manifest_sha256"]:
            return existing, False
        raise ArtifactError(
            f"{name}:v{version} already exists in {store.root} and is a different artifact; "
            f"load the downloaded folder by path ({source}) or pull into another MARSKIT_HOME"
        )
    with staging_dir(store.root / name) as tmp:
        for file in [MANIFEST, *manifest["files"]]:
            shutil.copyfile(source / file, tmp / file)
        verify_files(tmp, read_manifest(tmp))  # the copy, not just the source, is intact
        try:
            os.rename(tmp, final)
        except OSError:
            if not final.exists():
                raise
            return import_folder(source, store)  # another process imported it first
    log.info("imported %s:v%d into %s", name, version, store.root)
    return store.load(final), True
