"""The versioned artifact store: round trip, immutability, concurrency, tamper detection."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
from pathlib import Path

import pytest
import torch

from marskit.artifacts import ArtifactStore
from marskit.artifacts.manifest import FORMAT_VERSION
from marskit.errors import ArtifactError


def save_one(store: ArtifactStore, name: str = "enc", value: float = 1.0, parents=None):
    return store.save(
        kind="representation",
        name=name,
        tensors={"w": torch.full((3, 2), value), "b": torch.arange(4.0)},
        model_config={"latent_dim": 2},
        config={"steps": 10, "lr": 1e-4},
        metrics={"val/loss": 0.5},
        environment={"id": "Hopper-v5", "obs_dim": 11, "act_dim": 3},
        parents=parents or [{"type": "dataset", "id": "hopper/random-v0", "fingerprint": "ab" * 32}],
    )


def test_round_trip_restores_tensors_config_and_manifest() -> None:
    store = ArtifactStore()
    saved = save_one(store)
    loaded = store.load("enc")
    assert loaded.ref == "enc:v1" and loaded.kind == "representation"
    assert torch.equal(loaded.tensors()["w"], torch.ones(3, 2))
    assert loaded.model_config() == {"latent_dim": 2}
    manifest = loaded.manifest
    assert manifest == saved.manifest
    assert manifest["format_version"] == FORMAT_VERSION
    assert set(manifest["files"]) == {"README.md", "config.json", "model.safetensors"}
    assert manifest["config"] == {"steps": 10, "lr": 1e-4}
    assert manifest["created"].endswith("Z")
    assert manifest["parents"][0]["id"] == "hopper/random-v0"


def test_versions_are_immutable_and_refs_resolve() -> None:
    store = ArtifactStore()
    first = save_one(store, value=1.0)
    second = save_one(store, value=2.0)
    assert (first.version, second.version) == (1, 2)
    assert torch.equal(store.load("enc:v1").tensors()["w"], torch.ones(3, 2))
    assert store.load("enc:latest").version == 2
    assert store.load("enc").version == 2
    assert store.load(str(first.path)).version == 1


def test_unknown_refs_list_what_exists() -> None:
    store = ArtifactStore()
    save_one(store)
    save_one(store)
    with pytest.raises(ArtifactError, match=r"no artifact 'enc:v3' \(versions of enc: v1, v2\)"):
        store.load("enc:v3")
    with pytest.raises(ArtifactError, match=r"no artifact named 'x'.*artifacts: enc"):
        store.load("x")


def _save_in_process(root: str, queue) -> None:
    store = ArtifactStore(Path(root))
    queue.put(save_one(store).version)


def test_two_processes_saving_at_once_get_two_versions(tmp_path: Path) -> None:
    root = tmp_path / "store"
    context = mp.get_context("spawn")
    queue = context.Queue()
    workers = [context.Process(target=_save_in_process, args=(str(root), queue)) for _ in range(2)]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join(60)
    assert sorted(queue.get(timeout=5) for _ in workers) == [1, 2]
    assert [a.version for a in ArtifactStore(root).list()] == [1, 2]


@pytest.mark.parametrize("file", ["manifest.json", "config.json", "model.safetensors"])
def test_flipping_one_byte_of_any_file_is_detected(file: str) -> None:
    store = ArtifactStore()
    artifact = save_one(store)
    path = artifact.path / file
    data = bytearray(path.read_bytes())
    for position in (0, len(data) // 2, len(data) - 2):
        tampered = bytearray(data)
        tampered[position] ^= 0x01
        path.write_bytes(bytes(tampered))
        with pytest.raises(ArtifactError, match=file.replace(".", r"\.")):
            store.load("enc")
    path.write_bytes(bytes(data))
    store.load("enc")


def test_missing_and_extra_files_are_refused() -> None:
    store = ArtifactStore()
    artifact = save_one(store)
    (artifact.path / "notes.txt").write_text("hi")
    with pytest.raises(ArtifactError, match="not listed"):
        store.load("enc")
    (artifact.path / "notes.txt").unlink()
    os.remove(artifact.path / "model.safetensors")
    with pytest.raises(ArtifactError, match=r"model\.safetensors is missing"):
        store.load("enc")


def test_corrupt_manifest_json_names_the_file() -> None:
    artifact = save_one(ArtifactStore())
    (artifact.path / "manifest.json").write_text("{not json")
    with pytest.raises(ArtifactError, match=r"manifest\.json is not valid JSON"):
        ArtifactStore().load("enc")


def test_newer_format_version_is_refused_clearly() -> None:
    artifact = save_one(ArtifactStore())
    path = artifact.path / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["format_version"] = FORMAT_VERSION + 1
    path.write_text(json.dumps(manifest))
    with pytest.raises(ArtifactError, match="newer than this marskit reads"):
        ArtifactStore().load("enc")


def test_lineage_walks_parents_down_to_the_dataset() -> None:
    store = ArtifactStore()
    representation = save_one(store, name="rep")
    policy = save_one(store, name="pol", parents=[representation.as_parent()])
    chain = store.lineage(policy.ref)
    assert [entry.get("ref") or entry.get("id") for entry in chain] == [
        "pol:v1",
        "rep:v1",
        "hopper/random-v0",
    ]
    assert chain[1]["status"] == "verified"


def test_unwritable_home_fails_before_work(tmp_path: Path, monkeypatch) -> None:
    blocker = tmp_path / "file-not-folder"
    blocker.write_text("")
    monkeypatch.setenv("MARSKIT_HOME", str(blocker / "home"))
    with pytest.raises(Exception, match="not writable"):
        save_one(ArtifactStore())


def test_invalid_names_are_refused() -> None:
    with pytest.raises(ArtifactError, match="invalid artifact name"):
        save_one(ArtifactStore(), name="../escape")
