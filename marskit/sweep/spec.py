"""The sweep spec: a TOML grid of finetune trials and the representations they share.

    name = "smoke"
    envs = ["Hopper-v5"]
    schedules = ["constant:4"]
    methods = ["mars", "frameskip"]
    seeds = [0, 1]
    steps = 3000

    [pretrain]          # the representation of the mars trials, made once per (env, interval, settings)
    dataset_steps = 5000
    steps = 200

    [finetune]          # FinetuneConfig fields for every trial
    learning_starts = 500
    eval_every = 1000

Every key is checked before anything runs: an unknown key, env, method or algo, a malformed
schedule or an empty grid is a `ConfigError` naming the spec file.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from marskit.errors import ConfigError

# fields the grid sets for every trial; [finetune] and the variants may not set them
GRID_KEYS = ("env_id", "method", "algo", "schedule", "steps", "seed")
DATASET_KEYS = ("dataset_steps", "dataset_policy", "dataset_seed")


@dataclass(frozen=True)
class PretrainSpec:
    """How the representation of the mars trials is made: the dataset, then RepresentationConfig fields."""

    dataset_steps: int = 100_000  # environment steps collected for the pretraining dataset
    dataset_policy: str = "random"  # collection policy: random, colored:BETA, waypoint or a policy ref
    dataset_seed: int = 0  # seed of the collection
    settings: dict[str, Any] = field(default_factory=dict)  # RepresentationConfig fields (not interval)


@dataclass(frozen=True)
class SweepSpec:
    """The grid: every env x schedule x method x algo x steps x seed x variant is one trial."""

    name: str  # names every artifact the sweep makes (letters, digits, '.', '_', '-')
    envs: tuple[str, ...]  # gymnasium ids
    seeds: tuple[int, ...]  # one trial per seed
    schedules: tuple[str, ...] = ("constant:8",)  # interval schedules (ideal sees every step)
    methods: tuple[str, ...] = ("mars",)  # mars, ideal, frameskip, advance
    algos: tuple[str, ...] = ("td3",)  # td3, ddpg, ppo
    steps: tuple[int, ...] = (300_000,)  # environment-step budgets
    representation: str | None = None  # an existing representation ref for mars (skips pretraining)
    pretrain: PretrainSpec = field(default_factory=PretrainSpec)
    pretrain_variants: tuple[dict[str, Any], ...] = ({},)  # each: RepresentationConfig fields over [pretrain]
    finetune: dict[str, Any] = field(default_factory=dict)  # FinetuneConfig fields for every trial
    finetune_variants: tuple[dict[str, Any], ...] = ({},)  # each: FinetuneConfig fields over [finetune]
    learners: dict[str, dict[str, Any]] = field(default_factory=dict)  # per algo: its learner config fields


def load_spec(file: Path) -> SweepSpec:
    """Read and check a spec file; every error names the file and the key."""
    try:
        with open(file, "rb") as handle:
            values = tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"sweep spec {file} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"sweep spec {file} is not valid TOML: {exc}") from None
    return spec_from_dict(values, source=str(file))


def spec_from_dict(values: dict[str, Any], source: str = "sweep spec") -> SweepSpec:
    """The spec from a parsed TOML table: lists where the grid has lists, a scalar for a single value."""
    known = {f.name for f in dataclasses.fields(SweepSpec)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(
            f"{source}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(sorted(known))}"
        )
    if not isinstance(values.get("name"), str):
        raise ConfigError(f"{source}: `name` (a string) is required")
    grid: dict[str, Any] = {}
    for key, kind in (("envs", str), ("seeds", int), ("schedules", str), ("methods", str), ("algos", str)):
        if key in values:
            grid[key] = _list_of(values[key], kind, f"{source}: {key}")
    if "steps" in values:
        grid["steps"] = _list_of(values["steps"], int, f"{source}: steps")
    for key in ("envs", "seeds"):
        if key not in grid:
            raise ConfigError(f"{source}: `{key}` is required")
    representation = values.get("representation")
    if representation is not None and not isinstance(representation, str):
        raise ConfigError(f"{source}: representation must be a ref string, got {representation!r}")
    spec = SweepSpec(
        name=values["name"],
        representation=representation,
        pretrain=_pretrain(values.get("pretrain", {}), source),
        pretrain_variants=_tables(values.get("pretrain_variants", [{}]), f"{source}: pretrain_variants"),
        finetune=_table(values.get("finetune", {}), f"{source}: finetune"),
        finetune_variants=_tables(values.get("finetune_variants", [{}]), f"{source}: finetune_variants"),
        learners={
            k: _table(v, f"{source}: learners.{k}")
            for k, v in _table(values.get("learners", {}), f"{source}: learners").items()
        },
        **grid,
    )
    stray = sorted(set(spec.learners) - set(spec.algos))
    if stray:
        raise ConfigError(
            f"{source}: learners.{stray[0]} is set but {stray[0]!r} is not in algos {list(spec.algos)}"
        )
    for key in ("envs", "seeds", "schedules", "methods", "algos", "steps", "pretrain_variants"):
        if not getattr(spec, key):
            raise ConfigError(f"{source}: the grid is empty: `{key}` has no values")
    if not spec.finetune_variants:
        raise ConfigError(f"{source}: the grid is empty: `finetune_variants` has no values")
    for where, table in [("finetune", spec.finetune)] + [
        ("finetune_variants", v) for v in spec.finetune_variants
    ]:
        taken = sorted(set(table) & set(GRID_KEYS))
        if taken:
            raise ConfigError(
                f"{source}: {where} sets {', '.join(taken)}, which the grid sets for each trial"
            )
    for table in (spec.pretrain.settings, *spec.pretrain_variants):
        if "interval" in table:
            raise ConfigError(f"{source}: the pretrain interval is each schedule's c_max; do not set it")
    return spec


def _pretrain(table: Any, source: str) -> PretrainSpec:
    table = dict(_table(table, f"{source}: pretrain"))
    dataset = {k: table.pop(k) for k in DATASET_KEYS if k in table}
    for key, kind in (("dataset_steps", int), ("dataset_seed", int), ("dataset_policy", str)):
        if key in dataset and (not isinstance(dataset[key], kind) or isinstance(dataset[key], bool)):
            raise ConfigError(f"{source}: pretrain.{key} must be {kind.__name__}, got {dataset[key]!r}")
    if dataset.get("dataset_steps", 1) < 1:
        raise ConfigError(f"{source}: pretrain.dataset_steps must be at least 1")
    return PretrainSpec(**dataset, settings=table)


def _list_of(value: Any, kind: type, where: str) -> tuple[Any, ...]:
    items = value if isinstance(value, list) else [value]
    for item in items:
        if not isinstance(item, kind) or isinstance(item, bool):
            raise ConfigError(f"{where}: expected {kind.__name__} values, got {item!r}")
    return tuple(items)


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: expected a table, got {value!r}")
    return value


def _tables(value: Any, where: str) -> tuple[dict[str, Any], ...]:
    if not isinstance(value, list):
        raise ConfigError(f"{where}: expected a list of tables, got {value!r}")
    return tuple(_table(v, where) for v in value)
