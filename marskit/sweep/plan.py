"""A spec as a small DAG of tasks: datasets (collect), then representations (pretrain), then trials.

Planning builds and checks every config (FinetuneConfig, RepresentationConfig), makes each env once
and parses each schedule, so a bad spec fails here, before any task runs.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

from marskit.core.config import config_from_dict, config_to_dict
from marskit.errors import ConfigError
from marskit.sweep import names
from marskit.sweep.spec import SweepSpec


@dataclass(frozen=True)
class Task:
    """One unit of work a backend runs: a collect, a pretrain or a finetune trial."""

    kind: str  # "collect", "pretrain" or "finetune"
    name: str  # the dataset id, the representation name or the trial (policy) name
    params: dict[str, Any]  # JSON-ready arguments of the stage
    needs: tuple[str, ...] = ()  # names of the tasks whose outputs this one uses
    inputs: tuple[tuple[str, str], ...] = ()  # ("artifact", ref) / ("dataset", id) a scratch store needs
    fresh: bool = False  # a retry starts over instead of resuming from a checkpoint


@dataclass(frozen=True)
class Plan:
    datasets: tuple[Task, ...]
    representations: tuple[Task, ...]
    trials: tuple[Task, ...]

    @property
    def tasks(self) -> tuple[Task, ...]:
        return self.datasets + self.representations + self.trials


def plan_sweep(spec: SweepSpec, source: str = "sweep spec") -> Plan:
    """Every task of the spec, deduplicated: one dataset and one representation per distinct setting."""
    from marskit.artifacts.store import check_name
    from marskit.envs import make_env, parse_schedule
    from marskit.errors import ArtifactError

    try:
        check_name(spec.name)
    except ArtifactError as exc:
        raise ConfigError(f"{source}: name: {exc}") from None
    for env_id in spec.envs:
        make_env(env_id).close()  # an unknown env is a ConfigError naming close matches
    intervals = {schedule: parse_schedule(schedule).c_max for schedule in spec.schedules}
    datasets: dict[str, Task] = {}
    representations: dict[str, Task] = {}
    trials: dict[str, Task] = {}
    if spec.representation is not None and "mars" in spec.methods:
        _check_representation(spec.representation, set(intervals.values()))
    for env_id, schedule, method in itertools.product(spec.envs, spec.schedules, spec.methods):
        reps: list[tuple[str | None, str | None]] = [(None, None)]
        if method == "mars":
            reps = (
                [(spec.representation, _parent_dataset(spec.representation))] if spec.representation else []
            )
            for variant in spec.pretrain_variants:
                if spec.representation:
                    break
                dataset, rep = _pretrain_tasks(spec, env_id, intervals[schedule], variant, source)
                datasets.setdefault(dataset.name, dataset)
                representations.setdefault(rep.name, rep)
                reps.append((rep.name, dataset.name))
        for (rep, data), algo, steps, seed, variant in itertools.product(
            reps, spec.algos, spec.steps, spec.seeds, spec.finetune_variants
        ):
            trial = _trial(spec, env_id, schedule, method, algo, steps, seed, variant, (rep, data), source)
            trials.setdefault(trial.name, trial)  # ideal sees every step: one trial for all schedules
    return Plan(tuple(datasets.values()), tuple(representations.values()), tuple(trials.values()))


def _parent_dataset(ref: str) -> str | None:
    from marskit.artifacts import ArtifactStore

    parents = ArtifactStore().load(ref).manifest.get("parents", [])
    return next((p["id"] for p in parents if p.get("type") == "dataset"), None)


def _check_representation(ref: str, intervals: set[int]) -> None:
    from marskit.artifacts import ArtifactStore

    artifact = ArtifactStore().load(ref, kind="representation")  # fail before any trial runs
    interval = artifact.manifest["config"].get("interval")
    if intervals - {interval}:
        raise ConfigError(
            f"representation {artifact.ref} has interval {interval}; the schedules need {intervals}"
        )


def _pretrain_tasks(
    spec: SweepSpec, env_id: str, interval: int, variant: dict[str, Any], source: str
) -> tuple[Task, Task]:
    from marskit.representation import RepresentationConfig

    pretrain = spec.pretrain
    dataset = names.dataset_id(env_id, pretrain.dataset_policy, pretrain.dataset_steps, pretrain.dataset_seed)
    settings = {**pretrain.settings, **variant, "interval": interval}
    config = config_from_dict(RepresentationConfig, settings, source=f"{source}: pretrain")
    defaults = config_to_dict(RepresentationConfig())
    changed = {k: v for k, v in config_to_dict(config).items() if k != "interval" and v != defaults[k]}
    rep_name = names.representation_name(
        env_id, interval, pretrain.dataset_policy, changed, pretrain.dataset_steps, pretrain.dataset_seed
    )
    collect_inputs = (
        (("artifact", pretrain.dataset_policy),) if names.is_policy_ref(pretrain.dataset_policy) else ()
    )
    collect = Task(
        "collect",
        dataset,
        {
            "env_id": env_id,
            "policy": pretrain.dataset_policy,
            "steps": pretrain.dataset_steps,
            "seed": pretrain.dataset_seed,
        },
        inputs=collect_inputs,
    )
    rep = Task(
        "pretrain",
        rep_name,
        {"dataset": dataset, "config": config_to_dict(config), "checked": sorted({*settings} | {"steps"})},
        needs=(dataset,),
        inputs=(("dataset", dataset),),
    )
    return collect, rep


def _trial(
    spec: SweepSpec,
    env_id: str,
    schedule: str,
    method: str,
    algo: str,
    steps: int,
    seed: int,
    variant: dict[str, Any],
    inputs_of: tuple[str | None, str | None],
    source: str,
) -> Task:
    from marskit.finetune import FinetuneConfig

    representation, dataset = inputs_of
    overrides = {**spec.finetune, **variant}
    if algo in spec.learners:  # this algo's own learner settings, over any [finetune] learner table
        overrides["learner"] = {**overrides.get("learner", {}), **spec.learners[algo]}
    values = {"env_id": env_id, "method": method, "algo": algo, "steps": steps, "seed": seed, **overrides}
    if method != "ideal":
        values["schedule"] = schedule
    config = config_to_dict(config_from_dict(FinetuneConfig, values, source=f"{source}: finetune"))
    shown = schedule if method != "ideal" else None
    # the settings away from their defaults name the trial: a setting that a newer marskit adds (with
    # a default) or that a spec spells out at its default leaves finished trials finished
    defaults = config_to_dict(FinetuneConfig(algo=algo))
    key = [_differences(config, defaults), representation]
    name = names.trial_name(spec.name, env_id, method, algo, shown, seed, key)
    record = {
        "env": env_id,
        "schedule": shown,
        "method": method,
        "algo": algo,
        "seed": seed,
        "steps": steps,
        "overrides": variant,
        "representation": representation,
    }
    needs = (representation,) if representation and representation != spec.representation else ()
    inputs: tuple[tuple[str, str], ...] = (("artifact", representation),) if representation else ()
    if representation and dataset and config["representation_updates"]:
        inputs += (("dataset", dataset),)  # Algorithm 1's updates start from the pretraining data
    return Task(
        "finetune",
        name,
        {"config": config, "representation": representation, "record": record},
        needs=needs,
        inputs=inputs,
    )


def _differences(values: dict[str, Any], defaults: dict[str, Any]) -> dict[str, Any]:
    """The entries of `values` that differ from `defaults`, tables compared key by key."""
    changed: dict[str, Any] = {}
    for key, value in values.items():
        default = defaults.get(key)
        if isinstance(value, dict) and isinstance(default, dict):
            if inner := _differences(value, default):
                changed[key] = inner
        elif value != default:
            changed[key] = value
    return changed
