"""Stage 1 of MARS (Algorithm 1): pretrain the sc-VAE on a dataset and save a representation artifact.

The run folder holds the config, `train.csv` / `validation.csv` (+ tensorboard) and a resumable
checkpoint written every `checkpoint_interval` steps. A resumed run replays the same batches and
noise from the checkpoint, so on CPU it ends with exactly the weights of an uninterrupted run.
Nothing is half-written on Ctrl-C: checkpoints and artifacts are written to a staging folder and
renamed into place, and the artifact only appears once training has finished.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marskit.artifacts import Artifact, ArtifactStore
from marskit.artifacts.store import check_name
from marskit.core.checkpoint import load_state, save_state
from marskit.core.config import config_from_dict, config_to_dict, resolve_config
from marskit.core.runs import ProgressCallback, Run, recorded_config
from marskit.core.seeds import PretrainSeeds
from marskit.data.episodes import Episode
from marskit.data.windows import Windows, make_windows
from marskit.errors import ConfigError, RunError
from marskit.representation.config import RepresentationConfig
from marskit.representation.model import ModelConfig
from marskit.representation.quality import quality_from_windows
from marskit.representation.representation import Representation
from marskit.representation.trainer import RepresentationTrainer, set_statistics

log = logging.getLogger(__name__)
STAGE = "pretrain"
PARENTS = "parents.json"
PROGRESS_EVERY = 50


def pretrain(
    dataset: str | Path | None,
    config: RepresentationConfig | None = None,
    *,
    name: str | None = None,
    device: str = "auto",
    progress: ProgressCallback | None = None,
    resume: str | Path | None = None,
) -> Artifact:
    """Pretrain an sc-VAE on the dataset `dataset` (id or path) and save it as `name:vK`.

    A resumed run needs only its id: it keeps its config and name, and trains on the dataset it
    started with (refused if that dataset changed since).
    """
    from marskit.data.store import open_dataset

    if resume is not None:
        run = Run.open(resume, STAGE)
        recorded = run.recorded()
        config = config or config_from_dict(RepresentationConfig, recorded["config"], f"run {run.id}")
        if name is not None and name != recorded["name"]:
            raise ConfigError(f"run {run.id} makes the artifact {recorded['name']!r}, not {name!r}")
        name, dataset = recorded["name"], _recorded_dataset(run, dataset)
    if dataset is None or name is None:
        raise ConfigError("pretraining needs a dataset and a --name (or --resume RUN)")
    loaded = open_dataset(dataset)
    return pretrain_episodes(
        loaded.episodes,
        loaded.environment,
        [loaded.parent],
        config or RepresentationConfig(),
        name=name,
        device=device,
        progress=progress,
        resume=resume,
    )


def pretrain_config(
    file: Path | None = None, overrides: dict[str, Any] | None = None, resume: str | Path | None = None
) -> RepresentationConfig:
    """The config by the one merge rule: defaults < TOML < options; a resumed run keeps its own."""
    recorded = recorded_config(resume, STAGE)
    return resolve_config(RepresentationConfig, file, overrides, recorded, source=f"run {resume}")


def _recorded_parents(run: Run) -> list[dict[str, Any]]:
    return json.loads((run.path / PARENTS).read_text())


def _recorded_dataset(run: Run, given: str | Path | None) -> str:
    parent = _recorded_parents(run)[0]
    if given is not None and str(given) != parent["id"]:
        raise ConfigError(f"run {run.id} trains on {parent['id']}, not {given}; resume without DATASET")
    return str(parent["id"])


def pretrain_episodes(
    episodes: Sequence[Episode],
    environment: dict[str, Any],
    parents: list[dict[str, Any]],
    config: RepresentationConfig,
    *,
    name: str,
    device: str = "auto",
    progress: ProgressCallback | None = None,
    resume: str | Path | None = None,
    store: ArtifactStore | None = None,
) -> Artifact:
    """`pretrain` on episodes already in memory; `environment` is the dataset's spaces entry."""
    check_name(name)
    low = np.asarray(environment["action_low"], dtype=np.float32)
    high = np.asarray(environment["action_high"], dtype=np.float32)
    windows = make_windows(episodes, config.interval, low, high)
    seeds = PretrainSeeds.derive(config.seed)
    train, val = windows.split(config.val_fraction, seeds.split)
    model_config = ModelConfig(
        interval=config.interval,
        latent_dim=config.latent_dim,
        hidden=config.hidden,
        obs_dim=int(environment["obs_dim"]),
        act_dim=int(environment["act_dim"]),
        use_scale=config.use_scale,
        use_dynamics=config.use_dynamics,
        action_head=config.action_head,
        encoder_condition=config.encoder_condition,
    )
    representation = Representation.create(model_config, low, high, seed=seeds.weights)
    if config.standardize_states:
        set_statistics(representation, train)
    trainer = RepresentationTrainer(representation, config, device, seed=seeds.trainer)
    run = _open_run(config, name, parents, resume)
    try:
        metrics = train_loop(trainer, train, val if len(val) else None, run, progress)
    finally:
        run.close()
    trainer.refresh_bounds(windows)
    held = val if len(val) else train
    metrics.update(quality_from_windows(representation, held, seed=config.seed).headline())
    metrics["run_id"] = run.id
    artifact = representation.save(
        name,
        config=config_to_dict(config),
        metrics=metrics,
        parents=parents,
        environment=environment,
        store=store,
    )
    run.finish(artifact.ref)
    return artifact


def _open_run(
    config: RepresentationConfig, name: str, parents: list[dict[str, Any]], resume: str | Path | None
) -> Run:
    values = json.loads(json.dumps(config_to_dict(config)))
    if resume is None:
        run = Run.create(STAGE, name, values)
        (run.path / PARENTS).write_text(json.dumps(parents, indent=2))
        return run
    run = Run.open(resume, STAGE)
    resolve_config(RepresentationConfig, None, values, run.recorded()["config"], f"run {run.id}")
    if _recorded_parents(run) != parents:
        raise RunError(f"the dataset changed since run {run.id} started on it; start a new run")
    return run


def train_loop(
    trainer: RepresentationTrainer,
    train: Windows,
    val: Windows | None,
    run: Run,
    progress: ProgressCallback | None,
) -> dict[str, Any]:
    """Steps, logs, early stopping and checkpoints; returns the final validation metrics."""
    config = trainer.config
    tracker = {"best": float("inf"), "bad_evals": 0, "stopped": False}
    if run.checkpoint.is_dir():
        saved = load_state(run.checkpoint, device=trainer.device)
        trainer.load_state(saved["trainer"])
        tracker = saved["tracker"]
        run.truncate_logs(trainer.steps)
    running: dict[str, float] = {}
    counted = 0
    while trainer.steps < config.steps and not tracker["stopped"]:
        metrics = trainer.step(trainer.sample(train))
        running = {k: running.get(k, 0.0) + v for k, v in metrics.items()}
        counted += 1
        step = trainer.steps
        if progress is not None and step % PROGRESS_EVERY == 0:
            progress(step, config.steps, metrics)
        if step % config.eval_interval and step != config.steps:
            continue
        run.log("train", step, {k: v / counted for k, v in running.items()})
        running, counted = {}, 0
        if val is not None:
            result = trainer.evaluate(val)
            run.log("validation", step, result)
            _early_stopping(tracker, result["loss"], config.patience)
            if progress is not None:
                progress(
                    step,
                    config.steps,
                    {"val_loss": result["loss"], "val_rel_error": result["relative_error"]},
                )
        if step % config.checkpoint_interval == 0 or tracker["stopped"] or step == config.steps:
            save_state(run.checkpoint, {"trainer": trainer.state(), "tracker": tracker})
    final = trainer.evaluate(val if val is not None else train)
    prefix = "validation" if val is not None else "train"
    result: dict[str, Any] = {f"{prefix}/{k}": v for k, v in final.items()}
    result["steps_done"] = trainer.steps
    result["stopped_early"] = bool(tracker["stopped"])
    return result


def _early_stopping(tracker: dict[str, Any], loss: float, patience: int) -> None:
    if loss < tracker["best"]:
        tracker["best"], tracker["bad_evals"] = loss, 0
        return
    tracker["bad_evals"] += 1
    if patience and tracker["bad_evals"] >= patience:
        log.info("validation loss has not improved for %d evaluations: stopping", patience)
        tracker["stopped"] = True
