"""The whole pipeline on a small default: collect -> pretrain -> finetune -> evaluate -> plot."""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from marskit.artifacts import Artifact, ArtifactStore
from marskit.core.home import marskit_home
from marskit.core.runs import ProgressCallback
from marskit.data.collect import collect
from marskit.data.ids import next_free_id
from marskit.data.store import list_datasets
from marskit.envs import parse_schedule
from marskit.evaluation import EvaluationResult, evaluate
from marskit.finetune import FinetuneConfig, finetune
from marskit.plots import plot_runs
from marskit.representation import RepresentationConfig, pretrain

Stage = Callable[[str, str], AbstractContextManager[ProgressCallback]]
"""Opens a progress display for one stage: `stage(description, unit)`."""


@dataclass(frozen=True)
class QuickstartConfig:
    """Small enough for a few minutes on 2 CPU cores; large enough to see MARS start to move."""

    env_id: str = "Hopper-v5"  # environment of every stage
    schedule: str = "constant:8"  # the executor's interval schedule
    dataset_steps: int = 20_000  # random-policy steps collected for pretraining
    pretrain_steps: int = 3_000  # sc-VAE gradient steps
    finetune_steps: int = 40_000  # environment steps of MARS-TD3
    eval_episodes: int = 5  # episodes of the final evaluation
    seed: int = 0


@dataclass(frozen=True)
class QuickstartResult:
    dataset_id: str
    representation: Artifact
    policy: Artifact
    evaluation: EvaluationResult
    lineage: list[dict[str, Any]]
    plot: Path


def quickstart(config: QuickstartConfig, stage: Stage) -> QuickstartResult:
    name = config.env_id.split("-")[0].lower()
    base = f"quickstart/{name}-random-v0"
    dataset_id = base if base not in list_datasets() else next_free_id(base)
    with stage("collect", "steps") as progress:
        collect(
            config.env_id,
            "random",
            steps=config.dataset_steps,
            episodes=None,
            seed=config.seed,
            dataset_id=dataset_id,
            progress=progress,
        )
    interval = parse_schedule(config.schedule).c_max
    rep_config = RepresentationConfig(
        interval=interval,
        steps=config.pretrain_steps,
        seed=config.seed,
        eval_interval=500,
        checkpoint_interval=1000,
    )
    with stage("pretrain", "steps") as progress:
        representation = pretrain(dataset_id, rep_config, name=f"quickstart-{name}-rep", progress=progress)
    ft_config = FinetuneConfig(
        env_id=config.env_id,
        schedule=config.schedule,
        steps=config.finetune_steps,
        seed=config.seed,
        learning_starts=min(10_000, config.finetune_steps // 4),
        eval_every=max(config.finetune_steps // 8, 1),
        eval_episodes=3,
        representation_every=max(config.finetune_steps // 4, 1),
    )
    with stage("finetune", "env steps") as progress:
        result = finetune(representation.ref, ft_config, name=f"quickstart-{name}-mars", progress=progress)
    evaluation = evaluate(result.artifact.ref, episodes=config.eval_episodes)
    plot = plot_runs([result.run.id], marskit_home() / "quickstart" / "learning-curve.png")
    lineage = ArtifactStore().lineage(result.artifact.ref)
    return QuickstartResult(dataset_id, representation, result.artifact, evaluation, lineage, plot)
