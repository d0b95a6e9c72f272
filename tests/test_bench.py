"""The comparison table: per method, over seeds, from run records."""

from __future__ import annotations

from marskit.bench import summary_table


def test_summary_table_groups_methods_and_computes_statistics() -> None:
    records = [
        {"method": "mars", "algo": "td3", "seed": s, "final_return": r, "best_return": r + 10}
        for s, r in enumerate([100.0, 300.0, 200.0])
    ] + [{"method": "frameskip", "algo": "td3", "seed": 0, "final_return": 50.0, "best_return": 60.0}]
    table = summary_table(records).splitlines()
    assert table[2] == "| MARS-TD3 | 3 | 200 ± 82 | 200 | 210 |"
    assert table[3] == "| TD3-frameskip | 1 | 50 ± 0 | 50 | 60 |"


def test_compare_refuses_bad_inputs_before_any_run(tmp_path) -> None:
    import pytest

    from marskit.bench import compare
    from marskit.errors import ArtifactError, ConfigError

    with pytest.raises(ConfigError, match="accepted forms"):
        compare(
            "Hopper-v5", "sometimes:8", ["frameskip"], [0], 100, representation=None, workers=1, out=tmp_path
        )
    with pytest.raises(ArtifactError, match="no artifact named 'nope'"):
        compare("Hopper-v5", "constant:8", ["mars"], [0], 100, representation="nope", workers=1, out=tmp_path)
    assert not any(tmp_path.iterdir())


def test_representation_names_are_valid_artifact_names_for_every_override() -> None:
    from marskit.artifacts.store import check_name
    from marskit.sweep.names import representation_name

    assert representation_name("Hopper-v5", 8, "random", {}) == "hopper-c8"
    name = representation_name(
        "Hopper-v5", 8, "bench-ideal-s0:v1", {"bound_percentiles": [0, 100], "use_scale": False}
    )
    assert name == "hopper-c8-bench-ideal-s0-v1-bound_percentiles0_100-use_scaleFalse"
    check_name(name)  # raises on a name the artifact store refuses
