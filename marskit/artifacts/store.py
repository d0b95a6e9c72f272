"""The versioned artifact store: `MARSKIT_HOME/artifacts/NAME/vK/`, immutable once written.

A save stages the whole version in a temporary folder and renames it into place; when two
processes race for the same vK, the rename of the second fails and it takes the next number.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load_file, save_file

from marskit.artifacts.hashing import sha256_file
from marskit.artifacts.manifest import (
    MANIFEST,
    build_manifest,
    manifest_bytes,
    read_manifest,
    verify_files,
)
from marskit.core.atomic import staging_dir
from marskit.core.home import artifacts_root, ensure_writable
from marskit.errors import ArtifactError

MODEL = "model.safetensors"
CONFIG = "config.json"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$")
_REF = re.compile(r"^(?P<name>[^:/\\]+)(?::(?P<tag>latest|v(?P<version>\d+)))?$")


@dataclass(frozen=True)
class Artifact:
    """One verified version of an artifact: its folder and its manifest."""

    path: Path
    manifest: dict[str, Any]

    @property
    def name(self) -> str:
        return self.manifest["name"]

    @property
    def version(self) -> int:
        return self.manifest["version"]

    @property
    def kind(self) -> str:
        return self.manifest["kind"]

    @property
    def ref(self) -> str:
        return f"{self.name}:v{self.version}"

    def model_config(self) -> dict[str, Any]:
        return json.loads((self.path / CONFIG).read_text())

    def tensors(self, device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
        return load_file(str(self.path / MODEL), device=str(device))

    def as_parent(self) -> dict[str, Any]:
        """The entry a child artifact records for this one."""
        return {
            "type": "artifact",
            "kind": self.kind,
            "ref": self.ref,
            "manifest_sha256": sha256_file(self.path / MANIFEST),
        }


class ArtifactStore:
    """Saves, finds and verifies artifacts below `root` (default `MARSKIT_HOME/artifacts`)."""

    def __init__(self, root: Path | None = None) -> None:
        self.root = Path(root) if root is not None else artifacts_root()

    def save(
        self,
        *,
        kind: str,
        name: str,
        tensors: dict[str, torch.Tensor],
        model_config: dict[str, Any],
        config: dict[str, Any],
        metrics: dict[str, Any] | None = None,
        environment: dict[str, Any] | None = None,
        parents: list[dict[str, Any]] | None = None,
    ) -> Artifact:
        """Write a new version `NAME/vK+1`; never touches an existing version."""
        check_name(name)
        folder = ensure_writable(self.root / name)
        with staging_dir(folder) as tmp:
            save_file({k: v.detach().cpu().contiguous() for k, v in tensors.items()}, str(tmp / MODEL))
            (tmp / CONFIG).write_text(json.dumps(model_config, indent=2, sort_keys=True) + "\n")
            version = max(self.versions(name), default=0) + 1
            while True:
                manifest = build_manifest(
                    kind=kind,
                    name=name,
                    version=version,
                    folder=tmp,
                    config=config,
                    metrics=metrics or {},
                    environment=environment or {},
                    parents=parents or [],
                )
                (tmp / MANIFEST).write_bytes(manifest_bytes(manifest))
                try:
                    os.rename(tmp, folder / f"v{version}")
                    break
                except OSError:
                    if not (folder / f"v{version}").exists():
                        raise
                    version += 1  # another process took this number first
        return Artifact(folder / f"v{version}", manifest)

    def versions(self, name: str) -> list[int]:
        folder = self.root / name
        if not folder.is_dir():
            return []
        found = (p.name[1:] for p in folder.iterdir() if p.is_dir() and p.name.startswith("v"))
        return sorted(int(v) for v in found if v.isdigit())

    def names(self) -> list[str]:
        if not self.root.is_dir():
            return []
        return sorted(p.name for p in self.root.iterdir() if p.is_dir() and self.versions(p.name))

    def resolve(self, ref: str | Path) -> Path:
        """The folder of `name`, `name:latest`, `name:vK`, or a path to an artifact folder."""
        path = Path(ref)
        if (path / MANIFEST).is_file():
            return path
        match = _REF.match(str(ref))
        if match is None:
            raise ArtifactError(
                f"{ref!r} is neither an artifact folder nor a ref (NAME, NAME:latest, NAME:vK)"
            )
        name = match["name"]
        versions = self.versions(name)
        if not versions:
            known = ", ".join(self.names()) or "none"
            raise ArtifactError(f"no artifact named {name!r} in {self.root} (artifacts: {known})")
        version = int(match["version"]) if match["version"] else versions[-1]
        if version not in versions:
            listed = ", ".join(f"v{v}" for v in versions)
            raise ArtifactError(f"no artifact '{name}:v{version}' (versions of {name}: {listed})")
        return self.root / name / f"v{version}"

    def load(self, ref: str | Path, kind: str | None = None) -> Artifact:
        """Resolve and verify every hash; refuse a tampered, truncated or incomplete artifact."""
        folder = self.resolve(ref)
        manifest = read_manifest(folder)
        verify_files(folder, manifest)
        if kind is not None and manifest["kind"] != kind:
            raise ArtifactError(f"{ref} is a {manifest['kind']} artifact, not a {kind}")
        return Artifact(folder, manifest)

    def list(self) -> list[Artifact]:
        """Every version in the store, by name then version, manifests read but files not hashed."""
        found = []
        for name in self.names():
            for version in self.versions(name):
                folder = self.root / name / f"v{version}"
                try:
                    found.append(Artifact(folder, read_manifest(folder)))
                except ArtifactError:
                    continue
        return found

    def lineage(self, ref: str | Path) -> list[dict[str, Any]]:
        """The chain from `ref` down to its dataset: one entry per ancestor, first the artifact itself."""
        artifact = self.load(ref)
        chain: list[dict[str, Any]] = [{"type": "artifact", "kind": artifact.kind, "ref": artifact.ref}]
        frontier = artifact.manifest.get("parents", [])
        while frontier:
            parent, *rest = frontier
            entry = dict(parent)
            if parent.get("type") == "artifact":
                try:
                    found = self.load(parent["ref"])
                except ArtifactError as exc:
                    entry["status"] = f"unavailable: {exc}"
                else:
                    same = found.as_parent()["manifest_sha256"] == parent.get("manifest_sha256")
                    entry["status"] = "verified" if same else "changed since the child was made"
                    rest = found.manifest.get("parents", []) + rest
            chain.append(entry)
            frontier = rest
        return chain


def check_name(name: str) -> None:
    if not _NAME.match(name):
        raise ArtifactError(
            f"invalid artifact name {name!r}: use letters, digits, '.', '_' and '-' (first a letter or digit)"
        )
