"""Artifacts and datasets as one tar archive that travels between stores (another machine, a Ray node).

The archive holds `marskit-archive.json` (what is inside: each artifact's name, version and manifest
hash, each dataset's id and fingerprint), `artifacts/NAME/vK/...` and `datasets/ID/...`. Unpacking
stages everything, verifies every hash (each manifest against itself, each file against its manifest,
each dataset against its fingerprint, each packed parent against what its child recorded), and only
then renames each version into place. A version already in the store is never overwritten: an
identical one is left as it is, a different one is an error.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tarfile
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from marskit.artifacts.hashing import folder_fingerprint, sha256_file
from marskit.artifacts.manifest import MANIFEST, read_manifest, verify_files
from marskit.artifacts.store import ArtifactStore, check_name
from marskit.core.atomic import staging_dir
from marskit.errors import ArtifactError

INDEX = "marskit-archive.json"
ARCHIVE_FORMAT = 1


@dataclass(frozen=True)
class Packed:
    """One entry of an archive and what unpacking did with it ("added" or "present")."""

    type: str  # "artifact" or "dataset"
    ref: str  # NAME:vK for an artifact, the dataset id for a dataset
    status: str = "packed"


def pack(
    refs: list[str],
    file: Path,
    *,
    with_parents: bool = False,
    datasets: list[str] | None = None,
    store: ArtifactStore | None = None,
) -> list[Packed]:
    """Write `refs` (and their parents, and `datasets`) into the tar `file`, atomically."""
    data, entries = pack_bytes(refs, with_parents=with_parents, datasets=datasets, store=store)
    file = Path(file)
    file.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile(dir=file.parent, prefix=f".{file.name}.", delete=False) as handle:
        handle.write(data)
    os.replace(handle.name, file)
    return entries


def pack_bytes(
    refs: list[str],
    *,
    with_parents: bool = False,
    datasets: list[str] | None = None,
    store: ArtifactStore | None = None,
) -> tuple[bytes, list[Packed]]:
    """The archive as bytes (what a Ray task returns); every artifact is verified before it is packed."""
    store = store or ArtifactStore()
    artifacts = _collect_artifacts(store, refs, with_parents)
    dataset_ids = list(datasets or [])
    if with_parents:
        for artifact in artifacts:
            for parent in artifact.manifest.get("parents", []):
                if parent.get("type") == "dataset" and parent["id"] not in dataset_ids:
                    dataset_ids.append(parent["id"])
    index: dict[str, Any] = {"format": ARCHIVE_FORMAT, "artifacts": [], "datasets": []}
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w") as tar:
        for artifact in artifacts:
            tar.add(artifact.path, arcname=f"artifacts/{artifact.name}/v{artifact.version}")
            entry = {"name": artifact.name, "version": artifact.version, "kind": artifact.kind}
            index["artifacts"].append({**entry, "manifest_sha256": artifact.as_parent()["manifest_sha256"]})
        for dataset_id in dataset_ids:
            folder = _dataset_folder(dataset_id)
            tar.add(folder, arcname=f"datasets/{dataset_id}")
            index["datasets"].append({"id": dataset_id, "fingerprint": folder_fingerprint(folder)})
        raw = json.dumps(index, indent=2, sort_keys=True).encode()
        info = tarfile.TarInfo(INDEX)
        info.size = len(raw)
        tar.addfile(info, io.BytesIO(raw))
    packed = [Packed("artifact", f"{a['name']}:v{a['version']}") for a in index["artifacts"]]
    packed += [Packed("dataset", d["id"]) for d in index["datasets"]]
    return buffer.getvalue(), packed


def unpack(source: Path | bytes, store: ArtifactStore | None = None) -> list[Packed]:
    """Verify the whole archive, then add each version that the store lacks; refuse any mismatch."""
    store = store or ArtifactStore()
    name = "archive" if isinstance(source, bytes) else str(source)
    store.root.mkdir(parents=True, exist_ok=True)
    with staging_dir(store.root, prefix=".unpack-") as staged:
        index = _extract(source, staged, name)
        _verify(index, staged, name)
        done = [_install_artifact(store, staged, entry) for entry in index["artifacts"]]
        done += [_install_dataset(staged, entry) for entry in index["datasets"]]
    return done


def _collect_artifacts(store: ArtifactStore, refs: list[str], with_parents: bool) -> list[Any]:
    found: dict[str, Any] = {}
    frontier = list(refs)
    while frontier:
        artifact = store.load(frontier.pop(0))
        if artifact.ref in found:
            continue
        found[artifact.ref] = artifact
        if with_parents:
            parents = artifact.manifest.get("parents", [])
            frontier += [p["ref"] for p in parents if p.get("type") == "artifact"]
    return list(found.values())


def _dataset_folder(dataset_id: str) -> Path:
    from marskit.data import ids
    from marskit.errors import DatasetError

    ids.parse_id(dataset_id)
    if not ids.exists(dataset_id):
        raise DatasetError(f"dataset {dataset_id} is not in the Minari store ({ids.store_root()})")
    return ids.dataset_folder(dataset_id)


def _extract(source: Path | bytes, staged: Path, name: str) -> dict[str, Any]:
    """Regular files and folders only, below the staging folder; a truncated tar is refused here."""
    try:
        handle = io.BytesIO(source) if isinstance(source, bytes) else open(source, "rb")  # noqa: SIM115
        with handle, tarfile.open(fileobj=handle, mode="r:") as tar:
            for member in tar:
                parts = Path(member.name).parts
                if member.name.startswith("/") or ".." in parts or not (member.isfile() or member.isdir()):
                    raise ArtifactError(f"{name}: unsafe entry {member.name!r}; refusing the archive")
                tar.extract(member, staged, filter="data")
    except FileNotFoundError:
        raise ArtifactError(f"{name} does not exist") from None
    except (tarfile.TarError, EOFError, OSError) as exc:
        raise ArtifactError(f"{name} is truncated or not a marskit archive ({exc})") from None
    try:
        index = json.loads((staged / INDEX).read_text())
        if index.get("format") != ARCHIVE_FORMAT:
            raise ArtifactError(f"{name} has archive format {index.get('format')}; upgrade marskit")
        for entry in index["artifacts"]:
            check_name(entry["name"])
        return index
    except (FileNotFoundError, json.JSONDecodeError, KeyError, TypeError, AttributeError):
        raise ArtifactError(f"{name} is truncated or not a marskit archive (no valid {INDEX})") from None


def _verify(index: dict[str, Any], staged: Path, name: str) -> None:
    """Every manifest, every file hash, every dataset fingerprint, and packed parents against children."""
    hashes: dict[str, str] = {}
    for entry in index["artifacts"]:
        folder = staged / "artifacts" / entry["name"] / f"v{entry['version']}"
        ref = f"{entry['name']}:v{entry['version']}"
        if not (folder / MANIFEST).is_file():
            raise ArtifactError(f"{name}: {ref} is missing from the archive (truncated?)")
        manifest = read_manifest(folder)
        verify_files(folder, manifest)
        if (manifest["name"], manifest["version"]) != (entry["name"], entry["version"]):
            raise ArtifactError(
                f"{name}: {ref} holds the manifest of {manifest['name']}:v{manifest['version']}"
            )
        if sha256_file(folder / MANIFEST) != entry["manifest_sha256"]:
            raise ArtifactError(f"{name}: {ref} does not match the archive's index (altered)")
        hashes[ref] = entry["manifest_sha256"]
    fingerprints = {}
    for entry in index["datasets"]:
        folder = staged / "datasets" / entry["id"]
        if not folder.is_dir() or folder_fingerprint(folder) != entry["fingerprint"]:
            raise ArtifactError(f"{name}: dataset {entry['id']} is incomplete or was altered (fingerprint)")
        fingerprints[entry["id"]] = entry["fingerprint"]
    for entry in index["artifacts"]:
        folder = staged / "artifacts" / entry["name"] / f"v{entry['version']}"
        for parent in read_manifest(folder).get("parents", []):
            packed = hashes.get(parent.get("ref")) or fingerprints.get(parent.get("id"))
            recorded = parent.get("manifest_sha256") or parent.get("fingerprint")
            if packed is not None and packed != recorded:
                raise ArtifactError(
                    f"{name}: the packed parent {parent.get('ref') or parent.get('id')} "
                    f"is not the one {entry['name']}:v{entry['version']} was made from"
                )


def _install_artifact(store: ArtifactStore, staged: Path, entry: dict[str, Any]) -> Packed:
    ref = f"{entry['name']}:v{entry['version']}"
    source = staged / "artifacts" / entry["name"] / f"v{entry['version']}"
    final = store.root / entry["name"] / f"v{entry['version']}"
    final.parent.mkdir(parents=True, exist_ok=True)
    if not final.exists():
        try:
            os.rename(source, final)
            return Packed("artifact", ref, "added")
        except OSError:
            if not final.exists():
                raise
    if not (final / MANIFEST).is_file() or sha256_file(final / MANIFEST) != entry["manifest_sha256"]:
        raise ArtifactError(
            f"{ref} already exists in {store.root} and differs from the archive's; a version is never "
            f"overwritten (rename or remove the local one first)"
        )
    return Packed("artifact", ref, "present")


def _install_dataset(staged: Path, entry: dict[str, Any]) -> Packed:
    from minari.namespace import create_namespace, list_local_namespaces

    from marskit.data import ids

    dataset_id = entry["id"]
    namespace = ids.parse_id(dataset_id)[0]
    final = ids.dataset_folder(dataset_id)
    if final.exists():
        if folder_fingerprint(final) != entry["fingerprint"]:
            raise ArtifactError(
                f"dataset {dataset_id} already exists in {ids.store_root()} and differs from the "
                f"archive's; a dataset is never overwritten"
            )
        return Packed("dataset", dataset_id, "present")
    if namespace is not None and namespace not in list_local_namespaces():
        create_namespace(namespace)
    final.parent.mkdir(parents=True, exist_ok=True)
    # a rename from the artifact store works only on one filesystem: else copy into a hidden
    # folder beside the target first, so the dataset still appears all at once
    with staging_dir(final.parent, prefix=".marskit-staging-") as tmp:
        shutil.move(str(staged / "datasets" / dataset_id), tmp / "dataset")
        try:
            os.rename(tmp / "dataset", final)
        except OSError:
            if not final.exists() or folder_fingerprint(final) != entry["fingerprint"]:
                raise
            return Packed("dataset", dataset_id, "present")
    return Packed("dataset", dataset_id, "added")
