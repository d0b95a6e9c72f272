"""Every version in the store with its health: nothing corrupt is hidden or listed as healthy.

`survey` hashes every file of every version (the models are small), so `marskit artifacts list`
and `marskit artifacts verify` report the same status: `ok`, or `corrupt: why`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from marskit.artifacts.manifest import read_manifest, verify_files
from marskit.artifacts.store import ArtifactStore
from marskit.errors import ArtifactError


@dataclass(frozen=True)
class Checked:
    """One version folder and what checking it found; `manifest` is None when it cannot be read."""

    ref: str
    path: Path
    status: str  # "ok" or "corrupt: <why>"
    manifest: dict[str, Any] | None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def as_record(self) -> dict[str, Any]:
        """The `--json` form of `marskit artifacts list` (documented in docs/scripting.md)."""
        manifest = self.manifest or {}
        name, _, version = self.ref.rpartition(":v")
        return {
            "ref": self.ref,
            "name": manifest.get("name", name),
            "version": manifest.get("version", int(version) if version.isdigit() else None),
            "kind": manifest.get("kind"),
            "environment": (manifest.get("environment") or {}).get("id"),
            "created": manifest.get("created"),
            "parents": [p.get("ref") or p.get("id") for p in manifest.get("parents", [])],
            "path": str(self.path),
            "status": self.status,
        }


def check_folder(folder: Path, ref: str) -> Checked:
    """Read the manifest and hash every file of one version folder."""
    try:
        manifest = read_manifest(folder)
    except ArtifactError as exc:
        return Checked(ref, folder, f"corrupt: {exc}", None)
    try:
        verify_files(folder, manifest)
    except ArtifactError as exc:
        return Checked(ref, folder, f"corrupt: {exc}", manifest)
    return Checked(ref, folder, "ok", manifest)


def survey(store: ArtifactStore | None = None, ref: str | Path | None = None) -> list[Checked]:
    """Every version (or the one `ref` names), by name then version, each checked."""
    store = store or ArtifactStore()
    if ref is not None:
        folder = store.resolve(ref)
        try:
            manifest = read_manifest(folder)
            label = f"{manifest['name']}:v{manifest['version']}"
        except (ArtifactError, KeyError):
            label = f"{folder.parent.name}:{folder.name}"
        return [check_folder(folder, label)]
    return [
        check_folder(store.root / name / f"v{version}", f"{name}:v{version}")
        for name in store.names()
        for version in store.versions(name)
    ]


def require_healthy(checked: list[Checked]) -> None:
    """Raise when any version is corrupt, naming them (`marskit artifacts verify` exits 1)."""
    bad = [c for c in checked if not c.ok]
    if bad:
        names = ", ".join(c.ref for c in bad)
        raise ArtifactError(f"{len(bad)} of {len(checked)} artifact versions are corrupt: {names}")
