"""Archives that travel between stores: round trip with the lineage, and refusals of bad archives."""

from __future__ import annotations

import tarfile

import pytest
import torch
from typer.testing import CliRunner

from marskit.archive import pack, unpack
from marskit.artifacts import ArtifactStore
from marskit.data.collect import collect
from marskit.data.store import open_dataset
from marskit.errors import ArtifactError
from marskit_cli.main import app


def make_lineage(tag: float = 1.0) -> str:
    """A dataset, a representation made from it, a policy made from that: real store entries."""
    dataset = open_dataset(
        collect("Hopper-v5", "random", steps=60, episodes=None, seed=0, dataset_id="test/data-v0").id
    )
    store = ArtifactStore()
    rep = store.save(
        kind="representation",
        name="rep",
        tensors={"w": torch.full((3,), tag)},
        model_config={},
        config={"interval": 4},
        parents=[dataset.parent],
    )
    policy = store.save(
        kind="policy",
        name="pol",
        tensors={"w": torch.arange(4.0)},
        model_config={},
        config={},
        parents=[rep.as_parent()],
    )
    return policy.ref


def use_store(monkeypatch, tmp_path, name: str) -> None:
    monkeypatch.setenv("MARSKIT_HOME", str(tmp_path / name / "home"))
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / name / "minari"))


def test_pack_with_parents_and_unpack_elsewhere_keeps_the_verified_lineage(tmp_path, monkeypatch) -> None:
    ref = make_lineage()
    packed = CliRunner().invoke(app, ["artifacts", "pack", ref, str(tmp_path / "a.tar"), "--with-parents"])
    assert packed.exit_code == 0, packed.output
    entries = pack([ref], tmp_path / "b.tar", with_parents=True)
    assert [(e.type, e.ref) for e in entries] == [
        ("artifact", "pol:v1"),
        ("artifact", "rep:v1"),
        ("dataset", "test/data-v0"),
    ]
    use_store(monkeypatch, tmp_path, "other")
    assert {e.status for e in unpack(tmp_path / "a.tar")} == {"added"}
    chain = ArtifactStore().lineage("pol")
    assert chain[1]["status"] == "verified" and chain[2]["id"] == "test/data-v0"
    assert torch.equal(ArtifactStore().load("pol:v1").tensors()["w"], torch.arange(4.0))
    assert open_dataset("test/data-v0").fingerprint == chain[2]["fingerprint"]
    assert {e.status for e in unpack(tmp_path / "a.tar")} == {"present"}  # identical: a no-op


def test_a_different_version_in_the_store_is_never_overwritten(tmp_path, monkeypatch) -> None:
    pack([make_lineage(tag=1.0)], tmp_path / "a.tar", with_parents=True)
    use_store(monkeypatch, tmp_path, "other")
    make_lineage(tag=2.0)  # rep:v1 here holds other weights
    with pytest.raises(ArtifactError, match=r"already exists .* differs from the archive"):
        unpack(tmp_path / "a.tar")
    assert torch.equal(ArtifactStore().load("rep:v1").tensors()["w"], torch.full((3,), 2.0))


def test_a_tampered_or_truncated_archive_is_refused_with_one_line(tmp_path, monkeypatch) -> None:
    pack([make_lineage()], tmp_path / "a.tar")
    with tarfile.open(tmp_path / "a.tar") as tar:
        members = {m.name: tar.extractfile(m).read() for m in tar if m.isfile()}
    model = "artifacts/pol/v1/model.safetensors"
    members[model] = members[model][:-1] + bytes([members[model][-1] ^ 1])
    with tarfile.open(tmp_path / "tampered.tar", "w") as tar:
        for name, data in members.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, __import__("io").BytesIO(data))
    raw = (tmp_path / "a.tar").read_bytes()
    (tmp_path / "truncated.tar").write_bytes(raw[: len(raw) // 2])
    use_store(monkeypatch, tmp_path, "other")
    for name, message in (("tampered.tar", "corrupt or was modified"), ("truncated.tar", "truncated")):
        result = CliRunner().invoke(app, ["artifacts", "unpack", str(tmp_path / name)])
        assert result.exit_code == 1 and message in result.output, result.output
        assert len(result.output.strip().splitlines()) == 1
        assert ArtifactStore().names() == []  # nothing entered the store
        assert not any((tmp_path / "other" / "home" / "artifacts").iterdir())
