"""The manifest: what an artifact is, where it came from, and the hashes that prove it is intact."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from marskit.artifacts.hashing import sha256_bytes, sha256_file
from marskit.errors import ArtifactError

FORMAT_VERSION = 1
MANIFEST = "manifest.json"
SELF_HASH = "manifest_sha256"


def build_manifest(
    *,
    kind: str,
    name: str,
    version: int,
    folder: Path,
    config: dict[str, Any],
    metrics: dict[str, Any],
    environment: dict[str, Any],
    parents: list[dict[str, Any]],
) -> dict[str, Any]:
    from marskit.version import __version__

    files = {p.name: sha256_file(p) for p in sorted(folder.iterdir()) if p.name != MANIFEST}
    manifest = {
        "format_version": FORMAT_VERSION,
        "kind": kind,
        "name": name,
        "version": version,
        "created": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "marskit_version": __version__,
        "files": files,
        "config": config,
        "metrics": metrics,
        "environment": environment,
        "parents": parents,
    }
    manifest[SELF_HASH] = sha256_bytes(_canonical(manifest))
    return manifest


def manifest_bytes(manifest: dict[str, Any]) -> bytes:
    """The exact bytes of manifest.json; loading insists on them, so no byte can change unseen."""
    return (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode()


def read_manifest(folder: Path) -> dict[str, Any]:
    """Parse and check the manifest itself (not the files it lists)."""
    path = folder / MANIFEST
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ArtifactError(f"{path} is missing: {folder} is not a complete artifact") from None
    try:
        manifest = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ArtifactError(f"{path} is not valid JSON ({exc})") from None
    if not isinstance(manifest, dict) or "format_version" not in manifest:
        raise ArtifactError(f"{path} is not a marskit manifest")
    if not isinstance(manifest["format_version"], int) or manifest["format_version"] > FORMAT_VERSION:
        raise ArtifactError(
            f"{path} has format version {manifest['format_version']}, newer than this marskit reads "
            f"({FORMAT_VERSION}); upgrade marskit"
        )
    claimed = manifest.get(SELF_HASH)
    body = {k: v for k, v in manifest.items() if k != SELF_HASH}
    if claimed != sha256_bytes(_canonical(body)) or raw != manifest_bytes(manifest):
        raise ArtifactError(f"{path} was modified after it was written (its hash does not match)")
    return manifest


def verify_files(folder: Path, manifest: dict[str, Any]) -> None:
    """Every listed file exists with its recorded sha256, and nothing unlisted lies beside them."""
    listed = manifest.get("files", {})
    present = {p.name for p in folder.iterdir() if p.name != MANIFEST}
    for name in sorted(set(listed) - present):
        raise ArtifactError(f"{folder / name} is missing: the artifact is incomplete")
    for name in sorted(present - set(listed)):
        raise ArtifactError(f"{folder / name} is not listed in the manifest: the artifact was altered")
    for name, expected in sorted(listed.items()):
        if sha256_file(folder / name) != expected:
            raise ArtifactError(f"{folder / name} is corrupt or was modified (sha256 mismatch)")


def _canonical(manifest: dict[str, Any]) -> bytes:
    return json.dumps(manifest, sort_keys=True, separators=(",", ":")).encode()
