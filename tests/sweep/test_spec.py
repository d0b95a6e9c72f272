"""The spec and its bad inputs: one line, exit 2 (or 1), before any trial starts."""

from __future__ import annotations

import sys

import pytest
from typer.testing import CliRunner

from marskit.errors import ConfigError
from marskit.sweep import load_spec, plan, plan_sweep
from marskit_cli.main import app
from tests.sweep.helpers import tiny_spec, write_toml

EXAMPLE = """
name = "smoke"
envs = ["Hopper-v5"]
schedules = ["constant:4"]
methods = ["mars", "frameskip"]
seeds = [0, 1]
steps = 3000

[pretrain]          # the representation that mars trials use: made once per (env, interval, settings)
dataset_steps = 5000
steps = 200

[finetune]          # FinetuneConfig fields for every trial
learning_starts = 500
eval_every = 1000
"""


def test_the_documented_example_plans_one_dataset_one_representation_four_trials(tmp_path) -> None:
    spec = load_spec(write_text(tmp_path / "smoke.toml", EXAMPLE))
    plan = plan_sweep(spec)
    assert [t.name for t in plan.datasets] == ["hopper/random-5k-v0"]
    assert [t.name for t in plan.representations] == ["hopper-c4-random-5k-steps200"]
    assert plan.representations[0].params["config"]["interval"] == 4
    assert len(plan.trials) == 4 and len({t.name for t in plan.trials}) == 4
    mars = [t for t in plan.trials if t.params["config"]["method"] == "mars"]
    assert {t.needs for t in mars} == {("hopper-c4-random-5k-steps200",)}
    config = plan.trials[0].params["config"]
    assert (config["steps"], config["learning_starts"], config["eval_every"]) == (3000, 500, 1000)


def test_variants_multiply_trials_and_ideal_runs_once_for_all_schedules(tmp_path) -> None:
    values = tiny_spec(
        schedules=["constant:4", "constant:8"],
        methods=["mars", "ideal"],
        seeds=[0, 1],
        pretrain_variants=[{}, {"latent_dim": 4}],
        finetune_variants=[{}, {"gamma": 0.9}],
    )
    plan = plan_sweep(load_spec(write_toml(tmp_path / "s.toml", values)))
    assert len(plan.datasets) == 1  # one dataset serves both intervals and both variants
    assert len(plan.representations) == 4  # 2 intervals x 2 settings
    assert sum(t.params["config"]["method"] == "mars" for t in plan.trials) == 2 * 2 * 2 * 2
    assert sum(t.params["config"]["method"] == "ideal" for t in plan.trials) == 2 * 2


def test_each_algo_takes_its_own_learner_settings(tmp_path) -> None:
    learners = {"td3": {"batch_size": 32}, "ppo": {"n_steps": 64}}
    values = tiny_spec(algos=["td3", "ppo"], methods=["frameskip"], learners=learners)
    del values["finetune"]["learner"]  # a [finetune] learner table would apply to both
    plan = plan_sweep(load_spec(write_toml(tmp_path / "s.toml", values)))
    learner = {t.params["config"]["algo"]: t.params["config"]["learner"] for t in plan.trials}
    assert learner["ppo"]["n_steps"] == 64 and learner["td3"]["batch_size"] == 32


def test_a_trial_is_named_by_its_settings_away_from_the_defaults(tmp_path, monkeypatch) -> None:
    def names(**finetune) -> list[str]:
        values = tiny_spec(methods=["frameskip"], seeds=[0])
        values["finetune"].update(finetune)
        return [t.name for t in plan_sweep(load_spec(write_toml(tmp_path / "s.toml", values))).trials]

    plain = names()
    assert names(log_every=5000, gamma=0.99) == plain  # defaults spelled out: the same trial
    # an older marskit, without a setting that today's has at its default, named the same trial
    to_dict = plan.config_to_dict
    monkeypatch.setattr(
        plan, "config_to_dict", lambda c: {k: v for k, v in to_dict(c).items() if k != "log_every"}
    )
    assert names() == plain
    monkeypatch.undo()
    assert names(gamma=0.9) != plain
    assert names(learner={"batch_size": 32, "tau": 0.01}) != names(learner={"batch_size": 32})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"colour": "red"}, "unknown key(s) colour"),
        ({"envs": ["Hoppr-v5"]}, "unknown environment 'Hoppr-v5'"),
        ({"methods": ["mars", "teleport"]}, "'teleport' is not one of mars"),
        ({"seeds": []}, "the grid is empty: `seeds` has no values"),
        ({"finetune": {"learning_rate": 1.0}}, "unknown key(s) learning_rate"),
        ({"finetune": {"seed": 3}}, "sets seed, which the grid sets"),
        ({"schedules": ["sometimes:4"]}, "accepted forms"),
        ({"learners": {"ddpg": {"tau": 0.01}}}, "'ddpg' is not in algos"),
    ],
)
def test_a_bad_spec_is_one_line_and_exit_2_before_anything_runs(tmp_path, change, message) -> None:
    spec = write_toml(tmp_path / "bad.toml", tiny_spec(**change))
    result = CliRunner().invoke(app, ["sweep", str(spec), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert message in result.output and len(result.output.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists() and not (tmp_path / "marskit-home").exists()
    with pytest.raises(ConfigError):
        plan_sweep(load_spec(spec))


def test_ray_without_the_extra_or_an_unreachable_address_fails_before_any_trial(
    tmp_path, monkeypatch
) -> None:
    spec = write_toml(tmp_path / "s.toml", tiny_spec(methods=["frameskip"]))
    out = tmp_path / "out"
    unreachable = CliRunner().invoke(
        app, ["sweep", str(spec), "--backend", "ray", "--address", "127.0.0.1:9", "--out", str(out)]
    )
    assert unreachable.exit_code == 1 and "cannot reach the Ray cluster at 127.0.0.1:9" in unreachable.output
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the extra were not installed
    missing = CliRunner().invoke(app, ["sweep", str(spec), "--backend", "ray", "--out", str(out)])
    assert missing.exit_code == 2 and "pip install 'marskit[ray]'" in missing.output
    assert len(missing.output.strip().splitlines()) == 1
    assert not (out / "results.jsonl").exists()


def write_text(path, text):
    path.write_text(text)
    return path
