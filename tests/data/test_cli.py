"""`marskit collect` and `marskit datasets ...` through the root app: exit 0 / 1 / 2, one line."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
from typer.testing import CliRunner

from marskit.data.store import open_dataset
from marskit_cli.main import app

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, list(args))


def error_lines(result) -> list[str]:
    return [line for line in result.output.splitlines() if line.strip()]


def test_collect_then_list_and_show() -> None:
    result = run(
        "collect",
        "Hopper-v5",
        "--policy",
        "random",
        "--steps",
        "120",
        "--seed",
        "0",
        "--dataset-id",
        "cli/hopper-v0",
    )
    assert result.exit_code == 0, result.output
    assert "episodes" in result.output and "eta of the" in result.output
    assert open_dataset("cli/hopper-v0").steps == 120
    listed = run("datasets", "list")
    assert listed.exit_code == 0 and "cli/hopper-v0" in listed.output
    shown = run("datasets", "show", "cli/hopper-v0", "--interval", "4")
    assert shown.exit_code == 0, shown.output
    assert "c = 4" in shown.output and "█" in shown.output and "Hopper-v5" in shown.output


def test_budget_usage_errors_exit_2() -> None:
    for budget in ([], ["--steps", "10", "--episodes", "2"]):
        result = run("collect", "Hopper-v5", *budget, "--dataset-id", "cli/x-v0")
        assert result.exit_code == 2
        assert "exactly one of --steps and --episodes" in result.output
        assert "Traceback" not in result.output
    result = run("collect", "--steps", "10", "--dataset-id", "cli/x-v0")
    assert result.exit_code == 2 and "ENV_ID" in result.output


def test_dataset_errors_are_one_line_exit_1() -> None:
    assert run("collect", "Hopper-v5", "--steps", "20", "--dataset-id", "cli/hopper-v0").exit_code == 0
    again = run("collect", "Hopper-v5", "--steps", "20", "--dataset-id", "cli/hopper-v0")
    assert again.exit_code == 1
    assert error_lines(again) == [
        "marskit: error: dataset cli/hopper-v0 already exists and is never overwritten; "
        "use --dataset-id cli/hopper-v1"
    ]
    missing = run("datasets", "show", "cli/missing-v0")
    assert missing.exit_code == 1 and len(error_lines(missing)) == 1
    assert "unknown dataset 'cli/missing-v0'" in missing.output and "Traceback" not in missing.output
    bad_policy = run(
        "collect", "Hopper-v5", "--policy", "no-such-artifact", "--steps", "5", "--dataset-id", "cli/p-v0"
    )
    assert bad_policy.exit_code == 1 and len(error_lines(bad_policy)) == 1


def test_recipe_and_config_with_command_line_winning(tmp_path: Path) -> None:
    recipe = tmp_path / "recipe.toml"
    recipe.write_text(
        'env_id = "Hopper-v5"\npolicy = "colored:2"\nsteps = 100_000\nseed = 4\n'
        'dataset_id = "cli/recipe-v0"\n'
    )
    config = tmp_path / "config.toml"
    config.write_text("seed = 5\n")
    result = run("collect", "--recipe", str(recipe), "--config", str(config), "--episodes", "2")
    assert result.exit_code == 0, result.output
    loaded = open_dataset("cli/recipe-v0")
    assert len(loaded.episodes) == 2
    assert loaded.metadata["seed"] == 5 and loaded.metadata["algorithm_name"] == "colored:2"
    bad = tmp_path / "bad.toml"
    bad.write_text("stepz = 3\n")
    result = run("collect", "Hopper-v5", "--steps", "5", "--dataset-id", "cli/b-v0", "--config", str(bad))
    assert result.exit_code == 2 and "unknown key(s) stepz" in result.output


def test_import_d4rl(tmp_path: Path) -> None:
    with h5py.File(tmp_path / "d4rl.hdf5", "w") as handle:
        handle["observations"] = np.zeros((6, 11))
        handle["next_observations"] = np.ones((6, 11))
        handle["actions"] = np.zeros((6, 3))
        handle["rewards"] = np.ones(6)
        handle["terminals"] = np.eye(6, dtype=bool)[1]
        handle["timeouts"] = np.zeros(6, bool)
    result = run(
        "datasets",
        "import-d4rl",
        str(tmp_path / "d4rl.hdf5"),
        "--env",
        "Hopper-v5",
        "--dataset-id",
        "cli/d4rl-v0",
    )
    assert result.exit_code == 0, result.output
    assert [len(e) for e in open_dataset("cli/d4rl-v0").episodes] == [2, 4]
    (tmp_path / "cut.hdf5").write_bytes((tmp_path / "d4rl.hdf5").read_bytes()[:800])
    cut = run(
        "datasets",
        "import-d4rl",
        str(tmp_path / "cut.hdf5"),
        "--env",
        "Hopper-v5",
        "--dataset-id",
        "cli/cut-v0",
    )
    assert cut.exit_code == 1 and len(error_lines(cut)) == 1 and "corrupt" in cut.output


def test_help_names_the_policy_kinds() -> None:
    result = run("collect", "--help")
    assert result.exit_code == 0
    text = " ".join(result.output.replace("│", " ").split())  # undo rich's wrapping
    assert "colored:BETA" in text and "(REF: a policy artifact made by marskit finetune)" in text
