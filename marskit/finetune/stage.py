"""The finetune stage (Algorithm 1, stage 2): a learner in the latent action space of a representation,
or in the action space of a baseline, under fragmentary interaction; the result is a policy artifact.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from marskit.artifacts import Artifact, ArtifactStore
from marskit.artifacts.store import check_name
from marskit.core.config import config_from_dict, config_to_dict, resolve_config
from marskit.core.device import resolve_device
from marskit.core.runs import ProgressCallback, Run, recorded_config
from marskit.core.seeds import RunSeeds
from marskit.data.store import open_dataset
from marskit.envs import describe_spaces, make_env, parse_schedule
from marskit.errors import ConfigError, DatasetError, MarskitError, RunError
from marskit.evaluation import EvaluationResult
from marskit.finetune.config import FinetuneConfig
from marskit.finetune.loop import FinetuneLoop
from marskit.finetune.methods import build_env
from marskit.finetune.online import OnlineRepresentation
from marskit.finetune.policy import policy_tensors
from marskit.representation import (
    Representation,
    RepresentationConfig,
    RepresentationTrainer,
    load_representation,
)

log = logging.getLogger(__name__)
STAGE = "finetune"


@dataclass(frozen=True)
class FinetuneResult:
    artifact: Artifact
    run: Run
    evaluation: EvaluationResult
    env_steps_per_second: float


def finetune_config(
    file: Path | None = None, overrides: dict[str, Any] | None = None, resume: str | Path | None = None
) -> FinetuneConfig:
    """The config by the one merge rule: defaults < TOML < options; a resumed run keeps its own."""
    return resolve_config(FinetuneConfig, file, overrides, recorded_config(resume, STAGE), f"run {resume}")


def finetune(
    representation: str | Path | None,
    config: FinetuneConfig | None = None,
    *,
    name: str | None = None,
    device: str = "auto",
    progress: ProgressCallback | None = None,
    resume: str | Path | None = None,
) -> FinetuneResult:
    """Train a policy (MARS when `representation` is given, else the config's baseline method)."""
    loop = prepare_finetune(representation, config, name=name, device=device, resume=resume)
    return run_finetune(loop, progress)


def prepare_finetune(
    representation: str | Path | None,
    config: FinetuneConfig | None = None,
    *,
    name: str | None = None,
    device: str = "auto",
    resume: str | Path | None = None,
) -> FinetuneLoop:
    """Every check and every input loaded, the run folder made: what can fail fails here, early.

    A resumed run needs only its id: it keeps its config, its name and the exact representation
    version it started with (refused if that version changed or vanished).
    """
    torch_device = resolve_device(device)
    if resume is None:
        config = config or FinetuneConfig()
        name = name or f"{config.method}-{config.env_id.lower()}"
        check_name(name)
        rep = _representation(representation, config, torch_device)
        pin = None if rep is None or rep.artifact is None else rep.artifact.as_parent()
        env = build_env(config.method, config.env_id, _schedule(config), rep)
        run = Run.create(STAGE, name, config_to_dict(config), representation=pin)
        loop = FinetuneLoop(config, env, rep, _online(rep, config, torch_device), run, torch_device)
        loop.checkpoint()  # a run interrupted at once can be resumed too
        return loop
    run = Run.open(resume, STAGE)
    recorded = run.recorded()
    overrides = None if config is None else config_to_dict(config)
    config = resolve_config(FinetuneConfig, None, overrides, recorded["config"], source=f"run {run.id}")
    if name is not None and name != recorded["name"]:
        raise ConfigError(f"run {run.id} makes the artifact {recorded['name']!r}, not {name!r}")
    rep = _pinned_representation(run, recorded.get("representation"), representation, torch_device)
    env = build_env(config.method, config.env_id, _schedule(config), rep)
    loop = FinetuneLoop(config, env, rep, _online(rep, config, torch_device), run, torch_device)
    loop.restore()
    return loop


def run_finetune(loop: FinetuneLoop, progress: ProgressCallback | None = None) -> FinetuneResult:
    """Train to the end, evaluate, and save the policy artifact."""
    started, first_step = time.perf_counter(), loop.env_steps
    try:
        evaluation = loop.train(progress)
        loop.run.hparams(config_to_dict(loop.config), {"final/return_mean": evaluation.mean_return})
    except KeyboardInterrupt:
        raise RunError(
            f"interrupted at {loop.env_steps} environment steps; the last checkpoint is kept: "
            f"continue with --resume {loop.run.id}"
        ) from None
    finally:
        loop.run.close()
    rate = (loop.env_steps - first_step) / max(time.perf_counter() - started, 1e-9)
    artifact = _save_policy(loop, evaluation, rate)
    loop.run.finish(artifact.ref)
    return FinetuneResult(artifact, loop.run, evaluation, rate)


def _schedule(config: FinetuneConfig) -> str | None:
    return None if config.method == "ideal" else config.schedule


def _representation(ref: Any, config: FinetuneConfig, device: torch.device) -> Representation | None:
    if config.method != "mars":
        if ref is not None:
            raise ConfigError(f"method {config.method!r} takes no representation")
        return None
    if ref is None:
        raise ConfigError("MARS finetuning needs a representation ref (from `marskit pretrain`)")
    representation = load_representation(ref, device=device)
    env = make_env(config.env_id)
    representation.check_compatible(
        int(np.prod(env.observation_space.shape)),
        int(env.action_space.shape[0]),
        parse_schedule(config.schedule).c_max,
    )
    return representation


def _pinned_representation(
    run: Run, pin: dict[str, Any] | None, given: Any, device: torch.device
) -> Representation | None:
    """The exact representation version a run started with, verified against its manifest hash."""
    if pin is None:
        if given is not None:
            raise ConfigError(f"run {run.id} trains a baseline: it takes no representation")
        return None
    try:
        rep = load_representation(pin["ref"], device=device)
    except MarskitError as exc:
        raise RunError(f"run {run.id} started with {pin['ref']}, which cannot be loaded now: {exc}") from None
    assert rep.artifact is not None
    if rep.artifact.as_parent()["manifest_sha256"] != pin["manifest_sha256"]:
        raise RunError(f"{pin['ref']} changed since run {run.id} started with it; start a new run")
    if given is not None and ArtifactStore().resolve(given) != rep.artifact.path:
        raise ConfigError(f"run {run.id} started with {pin['ref']}, not {given}; resume without the ref")
    return rep


def _online(rep: Representation | None, config: FinetuneConfig, device: Any) -> OnlineRepresentation | None:
    if rep is None or not config.representation_updates:
        return None
    assert rep.artifact is not None
    pretrain_config = config_from_dict(RepresentationConfig, rep.artifact.manifest["config"])
    seed = RunSeeds.derive(config.seed).representation
    trainer = RepresentationTrainer(rep, pretrain_config, device, seed=seed)
    return OnlineRepresentation(rep, trainer, _dataset_episodes(rep), seed=seed)


def _dataset_episodes(rep: Representation) -> list:
    """The pretraining data (Algorithm 1's buffer D starts with it), if it is still here unchanged."""
    assert rep.artifact is not None
    for parent in rep.artifact.manifest.get("parents", []):
        if parent.get("type") != "dataset":
            continue
        try:
            dataset = open_dataset(parent["id"])
        except DatasetError as exc:
            log.warning("representation updates use online data only: %s", exc)
            return []
        if dataset.fingerprint != parent.get("fingerprint"):
            log.warning("dataset %s changed since pretraining; using online data only", parent["id"])
            return []
        return list(dataset.episodes)
    return []


def _save_policy(loop: FinetuneLoop, evaluation: EvaluationResult, rate: float) -> Artifact:
    config, policy, rep = loop.config, loop.policy(), loop.representation
    model_config = {
        "method": config.method,
        "algo": config.algo,
        "sequence_length": policy.sequence_length,
        "action_low": policy.action_low.tolist(),
        "action_high": policy.action_high.tolist(),
        "schedule": _schedule(config),
        "representation": None if rep is None else rep.model_config(),
    }
    parents = [] if rep is None or rep.artifact is None else [rep.artifact.as_parent()]
    metrics = {
        "eval/return_mean": evaluation.mean_return,
        "eval/return_std": evaluation.std_return,
        "eval/smoothness": evaluation.smoothness,
        "env_steps": loop.env_steps,
        "env_steps_per_second": rate,
        "run": loop.run.id,
    }
    return ArtifactStore().save(
        kind="policy",
        name=loop.name,
        tensors=policy_tensors(loop.driver.learner.actor_tensors(), rep),
        model_config=model_config,
        config=config_to_dict(config),
        metrics=metrics,
        environment=describe_spaces(make_env(config.env_id), config.env_id),
        parents=parents,
    )
