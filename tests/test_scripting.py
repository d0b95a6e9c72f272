"""Output for scripts: --json prints one JSON document and nothing else; pipes get full values."""

from __future__ import annotations

import json

import torch
from typer.testing import CliRunner

from marskit.artifacts import ArtifactStore
from marskit_cli.main import app
from tests.data.helpers import hopper

runner = CliRunner()
LONG = "a-representation-with-a-name-long-enough-to-be-cut-by-an-eighty-column-table-" + "x" * 10


def artifacts() -> None:
    store = ArtifactStore()
    parent = store.save(
        kind="representation",
        name=LONG,
        tensors={"w": torch.zeros(1)},
        model_config={},
        config={"interval": 4},
        environment={"id": "Hopper-v5"},
        parents=[{"type": "dataset", "id": "sc/h-v0", "fingerprint": "f" * 64}],
    )
    store.save(
        kind="policy",
        name="pol",
        tensors={"w": torch.zeros(1)},
        model_config={},
        config={},
        environment={"id": "Hopper-v5"},
        parents=[parent.as_parent()],
    )


def document(args: list[str]):
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return json.loads(result.output)  # nothing but the JSON


def test_artifacts_json_schemas() -> None:
    artifacts()
    listed = document(["artifacts", "list", "--json"])
    assert [r["ref"] for r in listed] == [f"{LONG}:v1", "pol:v1"]
    assert set(listed[1]) == {
        "ref", "name", "version", "kind", "environment", "created", "parents", "path", "status",
    }  # fmt: skip
    assert listed[1]["parents"] == [f"{LONG}:v1"] and listed[1]["status"] == "ok"
    shown = document(["artifacts", "show", "pol", "--json"])
    assert shown["ref"] == "pol:v1" and shown["manifest"]["kind"] == "policy"
    chain = document(["artifacts", "lineage", "pol", "--json"])
    assert [e.get("ref") or e.get("id") for e in chain] == ["pol:v1", f"{LONG}:v1", "sc/h-v0"]
    assert chain[1]["status"] == "verified"


def test_tables_keep_full_values_in_a_pipe() -> None:
    artifacts()
    listed = runner.invoke(app, ["artifacts", "list"])
    assert f"{LONG}:v1" in listed.output


def test_datasets_json_schemas() -> None:
    hopper("sc/h-v0", steps=40)
    assert [d["id"] for d in document(["datasets", "list", "--json"])] == ["sc/h-v0"]
    summary = document(["datasets", "show", "sc/h-v0", "--json", "--interval", "4"])
    assert summary["steps"] == 40 and summary["interval"] == 4 and len(summary["fingerprint"]) == 64
    assert len(summary["eta_counts"]) + 1 == len(summary["eta_edges"])
