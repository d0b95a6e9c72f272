"""The finetune stage (Algorithm 1, stage 2): a learner in the latent action space of a representation,
or in the action space of a baseline, under fragmentary interaction; the result is a policy artifact.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from marskit.artifacts import Artifact
from marskit.artifacts.store import check_name
from marskit.config import config_from_dict, config_to_dict
from marskit.data.store import open_dataset
from marskit.device import resolve_device
from marskit.envs import describe_spaces, make_env, parse_schedule
from marskit.errors import ConfigError, DatasetError, RunError
from marskit.evaluation import EvaluationResult
from marskit.latent_updates import OnlineRepresentation
from marskit.learners import DDPGConfig, PPOConfig, TD3Config
from marskit.loops import Session
from marskit.methods import METHODS, build_env
from marskit.policy import Policy, policy_tensors
from marskit.representation import (
    Representation,
    RepresentationConfig,
    RepresentationTrainer,
    load_representation,
)
from marskit.runs import ProgressCallback, Run

log = logging.getLogger(__name__)

ALGOS = ("td3", "ddpg", "ppo")
RewardForm = Literal["sum", "smdp"]


@dataclass(frozen=True)
class FinetuneConfig:
    """Everything that decides a finetune run's result; stored in the run folder and the policy."""

    env_id: str = "Hopper-v5"  # gymnasium id of the environment
    method: str = "mars"  # mars (latent actions) or a baseline: ideal, frameskip, advance
    algo: str = "td3"  # td3, ddpg or ppo
    schedule: str = "constant:8"  # interval schedule (ignored by ideal, which sees every step)
    steps: int = 300_000  # environment steps (not decisions) to train for
    seed: int = 0  # seeds the networks, the exploration, the episodes and the schedule
    gamma: float = 0.99  # discount factor
    reward_form: RewardForm = "sum"  # sum: summed rewards, gamma per decision (paper); smdp: gamma^i, gamma^k
    learning_starts: int = 10_000  # environment steps of uniformly random actions before learning
    buffer_size: int = 1_000_000  # decisions kept in the replay buffer
    updates_per_decision: int = 1  # learner updates after each decision
    eval_every: int = 20_000  # environment steps between evaluations (deterministic policy)
    eval_episodes: int = 5  # episodes per evaluation, on a fresh seeded environment
    checkpoint_every: int = 50_000  # environment steps between checkpoints (taken at an episode end)
    # Algorithm 1 keeps training the sc-VAE on played windows; measured on Hopper-v5 constant:8
    # (docs/benchmarks.md) the runs without it kept what they learned, so it is off by default
    representation_updates: bool = False
    representation_every: int = 10_000  # environment steps between representation updates
    representation_steps: int = 200  # sc-VAE gradient steps per update
    reencode: bool = True  # re-encode stored latent actions after each representation update
    actor_refit_steps: int = 0  # td3/ddpg: actor steps after each update to keep its sequences (0: off)
    td3: TD3Config = field(default_factory=TD3Config)
    ddpg: DDPGConfig = field(default_factory=DDPGConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"method {self.method!r} is unknown; choose one of {', '.join(METHODS)}")
        if self.algo not in ALGOS:
            raise ConfigError(f"algo {self.algo!r} is unknown; choose one of {', '.join(ALGOS)}")
        if self.reward_form not in ("sum", "smdp"):
            raise ConfigError(f"reward_form must be 'sum' or 'smdp', got {self.reward_form!r}")
        for name in (
            "steps",
            "eval_every",
            "eval_episodes",
            "checkpoint_every",
            "buffer_size",
            "representation_every",
            "updates_per_decision",
        ):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.learning_starts < 0 or self.representation_steps < 0 or self.actor_refit_steps < 0:
            raise ConfigError("learning_starts, representation_steps and actor_refit_steps must be >= 0")
        if self.actor_refit_steps and self.algo == "ppo":
            raise ConfigError("actor_refit_steps needs a deterministic actor: use algo td3 or ddpg")
        if not 0.0 < self.gamma <= 1.0:
            raise ConfigError(f"gamma must be in (0, 1], got {self.gamma}")


@dataclass(frozen=True)
class FinetuneResult:
    artifact: Artifact
    run: Run
    evaluation: EvaluationResult
    env_steps_per_second: float


def finetune(
    representation: str | Path | None,
    config: FinetuneConfig,
    *,
    name: str,
    device: str = "auto",
    progress: ProgressCallback | None = None,
    resume: str | Path | None = None,
) -> FinetuneResult:
    """Train a policy (MARS when `representation` is given, else the config's baseline method)."""
    session = prepare_finetune(representation, config, name=name, device=device, resume=resume)
    return run_finetune(session, progress)


def prepare_finetune(
    representation: str | Path | None,
    config: FinetuneConfig,
    *,
    name: str,
    device: str = "auto",
    resume: str | Path | None = None,
) -> Session:
    """Every check and every input loaded, the run folder made: what can fail fails here, early."""
    torch_device = resolve_device(device)
    if resume is not None:
        run = Run.open(resume, "finetune")
        recorded = run.recorded()
        config = config_from_dict(FinetuneConfig, recorded["config"], source=f"run {run.id}")
        representation = recorded.get("representation")
        name = recorded["name"]
    check_name(name)
    rep = _representation(representation, config, torch_device)
    env = build_env(config.method, config.env_id, _schedule(config), rep)
    if resume is None:
        ref = None if representation is None else str(representation)
        run = Run.create("finetune", name, config_to_dict(config), representation=ref)
    session = Session(config, env, rep, _online(rep, config, torch_device), run, torch_device)
    if resume is not None:
        session.restore()
    return session


def run_finetune(session: Session, progress: ProgressCallback | None = None) -> FinetuneResult:
    """Train to the end, evaluate, and save the policy artifact."""
    started, first_step = time.perf_counter(), session.env_steps
    try:
        evaluation = session.train(progress)
    except KeyboardInterrupt:
        raise RunError(
            f"interrupted at {session.env_steps} environment steps; continue with --resume {session.run.id}"
        ) from None
    finally:
        session.run.close()
    rate = (session.env_steps - first_step) / max(time.perf_counter() - started, 1e-9)
    artifact = _save_policy(session, session.config, session.name, evaluation, rate)
    return FinetuneResult(artifact, session.run, evaluation, rate)


def _schedule(config: FinetuneConfig) -> str | None:
    return None if config.method == "ideal" else config.schedule


def _representation(ref: Any, config: FinetuneConfig, device: Any) -> Representation | None:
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


def _online(rep: Representation | None, config: FinetuneConfig, device: Any) -> OnlineRepresentation | None:
    if rep is None or not config.representation_updates:
        return None
    assert rep.artifact is not None
    pretrain_config = config_from_dict(RepresentationConfig, rep.artifact.manifest["config"])
    trainer = RepresentationTrainer(rep, pretrain_config, device, seed=config.seed + 7)
    return OnlineRepresentation(rep, trainer, _dataset_episodes(rep), seed=config.seed + 11)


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


def _save_policy(
    session: Any, config: FinetuneConfig, name: str, evaluation: EvaluationResult, rate: float
) -> Artifact:
    from marskit.artifacts import ArtifactStore

    policy: Policy = session.policy()
    rep = session.representation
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
        "env_steps": session.env_steps,
        "env_steps_per_second": rate,
        "run": session.run.id,
    }
    return ArtifactStore().save(
        kind="policy",
        name=name,
        tensors=policy_tensors(session.learner.actor_tensors(), rep),
        model_config=model_config,
        config=config_to_dict(config),
        metrics=metrics,
        environment=describe_spaces(make_env(config.env_id), config.env_id),
        parents=parents,
    )
