"""`marskit collect`: step an environment with a collection policy and write a Minari dataset.

With `num_envs = K` the budget is split over K processes, each with its own environment and policy.
Worker w seeds its first reset with `seed + w` and its policy with SeedSequence(seed, spawn_key=(w,)),
and the episodes are stored in worker order, so the same seed and K give the same dataset.
"""

from __future__ import annotations

import logging
import multiprocessing
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from marskit.artifacts.hashing import folder_fingerprint
from marskit.core.config import read_toml, resolve_config, setting
from marskit.core.runs import ProgressCallback
from marskit.data import ids
from marskit.data.episodes import Episode
from marskit.data.goals import record_dict_observations, stored_spaces
from marskit.data.metadata import ENV_DEFAULTS, eval_env_spec, provenance_default, requirements
from marskit.data.policies import check_policy_fits, env_kwargs_for, make_policy
from marskit.data.rollout import Budget, run_episodes
from marskit.data.summary import DatasetSummary, summarize
from marskit.data.workers import run_workers
from marskit.data.writer import write_dataset
from marskit.envs.make import describe_spaces, make_env
from marskit.errors import ConfigError
from marskit.version import __version__

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CollectConfig:
    """The fields of `marskit collect` (and of a recipe or --config TOML file)."""

    env_id: str = setting(help="gymnasium id, e.g. Hopper-v5 or PointMaze_Medium-v3")
    dataset_id: str = setting(help="the new Minari id namespace/name-vN; never overwritten")
    policy: str = setting(
        "random",
        "random | colored:BETA (0 white, 1 pink, 2 red) | mix or mix:uniform,hold,bangbang,sine,colored "
        "(segments of structured signals) | waypoint (PointMaze) | "
        "REF (REF: a policy artifact made by marskit finetune)",
    )
    steps: int | None = setting(None, "collect this many steps (or give episodes)")
    episodes: int | None = setting(None, "or collect this many episodes")
    seed: int = setting(0, "seeds the environments and the policies")
    num_envs: int = setting(1, "collect in this many worker processes")
    description: str | None = setting(None, "stored in the dataset's metadata")
    author: str | None = setting(None, "Minari's author [default: $MARSKIT_AUTHOR]")
    author_email: str | None = setting(None, "Minari's author email [default: $MARSKIT_AUTHOR_EMAIL]")
    code_permalink: str | None = setting(
        None, "link to the code that made the data [default: $MARSKIT_CODE_PERMALINK]"
    )

    def __post_init__(self) -> None:
        if (self.steps is None) == (self.episodes is None):
            raise ConfigError("give exactly one of steps and episodes")
        if (self.steps or self.episodes or 0) < 1:
            raise ConfigError("steps/episodes must be at least 1")
        if self.num_envs < 1:
            raise ConfigError(f"num_envs must be at least 1, got {self.num_envs}")


def collect_config(
    recipe: Path | None = None, file: Path | None = None, overrides: dict[str, Any] | None = None
) -> CollectConfig:
    """The merge rule of every stage (defaults < files < options), with a recipe below the config
    file; a budget given on the command line replaces the files' budget (steps or episodes)."""
    values: dict[str, Any] = {}
    for source in (recipe, file):
        if source is not None:
            values.update(read_toml(source))
    given = {k: v for k, v in (overrides or {}).items() if v is not None}
    if "steps" in given or "episodes" in given:
        values.pop("steps", None)
        values.pop("episodes", None)
    values.update(given)
    if ("steps" in values) == ("episodes" in values):
        raise ConfigError("give exactly one of --steps and --episodes")
    for key, flag in (("env_id", "ENV_ID"), ("dataset_id", "--dataset-id")):
        if key not in values:
            raise ConfigError(f"missing {flag} (on the command line or in --recipe/--config)")
    return resolve_config(CollectConfig, None, values, source="collect options")


def split_budget(budget: Budget, workers: int) -> list[Budget]:
    """Share steps or episodes over workers as evenly as possible (the first ones take the rest)."""
    total = budget.steps if budget.steps is not None else budget.episodes
    assert total is not None
    shares = [total // workers + (w < total % workers) for w in range(workers)]
    if budget.steps is not None:
        return [Budget(steps=s) for s in shares]
    return [Budget(episodes=s) for s in shares]


def collect_worker(
    env_id: str, policy: str, budget: Budget, seed: int, worker: int, reports: Any = None
) -> list[Episode]:
    """Worker w's episodes; `reports` (a queue, or a callable in-process) receives its progress."""
    env, recorder = record_dict_observations(make_env(env_id, **env_kwargs_for(policy)))
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(worker,)))
    agent = make_policy(policy, env, rng)
    if reports is None:
        report = None
    elif callable(reports):
        report = reports
    else:

        def report(steps: int, episodes: int) -> None:
            reports.put((worker, steps, episodes))

    try:
        episodes = run_episodes(env, agent, budget, seed + worker, report)
        return episodes if recorder is None else recorder.attach(episodes)
    finally:
        env.close()


class _Progress:
    """Turns per-worker (steps, episodes) reports into throttled `progress(done, total, metrics)`."""

    def __init__(self, callback: ProgressCallback | None, budget: Budget, workers: int) -> None:
        self.callback = callback
        self.total = budget.steps if budget.steps is not None else budget.episodes
        self.by_steps = budget.steps is not None
        self.steps = [0] * workers
        self.episodes = [0] * workers
        self.start = self.last = time.perf_counter()

    def __call__(self, worker: int, steps: int, episodes: int, force: bool = False) -> None:
        self.steps[worker], self.episodes[worker] = steps, episodes
        now = time.perf_counter()
        if self.callback is None or (now - self.last < 0.2 and not force):
            return
        self.last = now
        steps_done, episodes_done = sum(self.steps), sum(self.episodes)
        rate = steps_done / max(now - self.start, 1e-9)
        done = steps_done if self.by_steps else episodes_done
        self.callback(done, int(self.total or 0), {"episodes": episodes_done, "steps/s": rate})


def _run_parallel(config: CollectConfig, shares: list[Budget], progress: _Progress) -> list[list[Episode]]:
    """One worker process per share; they stop with this process (see marskit.data.workers)."""
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    context = multiprocessing.get_context(method)
    if method == "forkserver":  # import mujoco and marskit once, then fork each worker from there
        context.set_forkserver_preload([__name__])
    tasks = [(config.env_id, config.policy, share, config.seed, w) for w, share in enumerate(shares)]
    return run_workers(context, collect_worker, tasks, lambda w, values: progress(w, *values))


def collect(
    env_id: str,
    policy: str,
    *,
    steps: int | None,
    episodes: int | None,
    seed: int,
    dataset_id: str,
    num_envs: int = 1,
    description: str | None = None,
    progress: ProgressCallback | None = None,
    **provenance: str | None,
) -> DatasetSummary:
    """Collect `steps` steps or `episodes` episodes into the new Minari dataset `dataset_id`;
    `provenance` takes `author`, `author_email` and `code_permalink`."""
    config = CollectConfig(
        env_id, dataset_id, policy, steps, episodes, seed, num_envs, description, **provenance
    )
    return collect_from_config(config, progress)


def check_collect(config: CollectConfig) -> gym.Env:
    """Fail fast on a taken id, an unknown env or a bad policy; returns the env, ready to describe."""
    ids.require_free(config.dataset_id)
    check_policy_fits(config.policy, config.env_id)
    env = make_env(config.env_id, **env_kwargs_for(config.policy))
    make_policy(config.policy, env, np.random.default_rng(0))
    return env


def collect_from_config(config: CollectConfig, progress: ProgressCallback | None = None) -> DatasetSummary:
    """Collect as `config` says (the CLI's entry point: recipe and config files give the same type)."""
    env = check_collect(config)  # before spending minutes collecting
    budget = Budget(config.steps, config.episodes)
    shares = split_budget(budget, config.num_envs)
    tracker = _Progress(progress, budget, config.num_envs)
    started = time.perf_counter()
    if config.num_envs == 1:
        per_worker = [
            collect_worker(
                config.env_id, config.policy, shares[0], config.seed, 0, lambda s, e: tracker(0, s, e)
            )
        ]
    else:
        per_worker = _run_parallel(config, shares, tracker)
    elapsed = time.perf_counter() - started
    episodes = [episode for worker in per_worker for episode in worker]
    # Minari keeps a per-episode seed: the seeded first reset of each worker.
    seeds = [
        config.seed + w if i == 0 else None for w, worker in enumerate(per_worker) for i in range(len(worker))
    ]
    tracker(0, tracker.steps[0], tracker.episodes[0], force=True)
    log.info("collected %d steps in %.1f s", sum(len(e) for e in episodes), elapsed)
    description = config.description or (
        f"{config.env_id}, {config.policy} policy, seed {config.seed}, collected by marskit collect"
    )
    observation_space, action_space, spec = stored_spaces(env)  # the env's own (a Dict for mazes)
    folder = write_dataset(
        config.dataset_id,
        episodes,
        env=env,
        observation_space=observation_space,
        action_space=action_space,
        algorithm_name=config.policy,
        description=description,
        seeds=seeds,
        extra_metadata={
            "seed": config.seed,
            "num_envs": config.num_envs,
            "collected_by": f"marskit {__version__}",
        },
        provenance=_provenance(config, env, spec),
    )
    env.close()
    return summarize(
        config.dataset_id, episodes, describe_spaces(env, config.env_id), folder_fingerprint(folder)
    )


def _provenance(config: CollectConfig, env: gym.Env, spec: Any) -> dict[str, Any]:
    """Minari's optional metadata: who collected it (option or environment default), what rebuilds
    the env, and the env evaluation should use."""
    given = {field: getattr(config, field) or provenance_default(field) for field in ENV_DEFAULTS}
    return {
        **{k: v for k, v in given.items() if v is not None},
        "requirements": requirements(spec),
        "eval_env": eval_env_spec(env, spec),
    }
