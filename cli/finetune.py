"""`marskit finetune`, `marskit baseline` and `marskit evaluate`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer
from rich.table import Table

from marskit.core.config import field_help
from marskit.envs import parse_schedule
from marskit.evaluation import evaluate as evaluate_policy
from marskit.finetune import FinetuneConfig, FinetuneResult, finetune_config, prepare_finetune, run_finetune
from marskit_cli.common import config_option, console, device_option, progress_bar, show_path


def _schedule(value: str | None) -> str | None:
    if value is not None:
        try:
            parse_schedule(value)
        except ValueError as exc:
            raise typer.BadParameter(str(exc)) from None
    return value


def _positive(value: int | None) -> int | None:
    if value is not None and value < 1:
        raise typer.BadParameter(f"must be at least 1, got {value}")
    return value


def option(field: str, *flags: str, **kwargs: Any) -> Any:
    """A command-line option for a FinetuneConfig field, with the field's own help text."""
    return typer.Option(
        None, *flags, help=field_help(FinetuneConfig, field) + kwargs.pop("extra", ""), **kwargs
    )


ENV = option("env_id", "--env")
ALGO = option("algo", "--algo")
STEPS = option("steps", "--steps", callback=_positive)
SEED = option("seed", "--seed")
REWARD_FORM = option("reward_form", "--reward-form")
RESUME = typer.Option(
    None, "--resume", help="Continue an interrupted run: its RUN id alone (it keeps its own settings)."
)


def finetune(
    representation: str = typer.Argument(
        None, help="Representation ref (NAME, NAME:vK, or a folder) from `marskit pretrain`."
    ),
    env: str = ENV,
    algo: str = ALGO,
    schedule: str = option("schedule", "--schedule", callback=_schedule),
    steps: int = STEPS,
    seed: int = SEED,
    reward_form: str = REWARD_FORM,
    representation_updates: bool = option(
        "representation_updates", "--representation-updates/--no-representation-updates"
    ),
    name: str = typer.Option(None, "--name", help="Name of the policy artifact (default: mars-ENV)."),
    resume: str = RESUME,
    config: Path = config_option(),
    device: str = device_option(),
) -> None:
    """Finetune a learner in a representation's latent action space (MARS, Algorithm 1 stage 2)."""
    if representation is None and resume is None:
        raise typer.BadParameter("give a representation ref, or --resume RUN", param_hint="REPRESENTATION")
    options = {
        "env_id": env,
        "algo": algo,
        "schedule": schedule,
        "steps": steps,
        "seed": seed,
        "reward_form": reward_form,
        "representation_updates": representation_updates,
        "method": "mars",
    }
    _train(representation, finetune_config(config, options, resume), name, device, resume)


def baseline(
    method: str = typer.Argument(..., help="ideal (TD3 observing every step), frameskip or advance."),
    env: str = ENV,
    algo: str = ALGO,
    schedule: str = option("schedule", "--schedule", callback=_schedule, extra=" Not for ideal."),
    steps: int = STEPS,
    seed: int = SEED,
    reward_form: str = REWARD_FORM,
    name: str = typer.Option(None, "--name", help="Name of the policy artifact (default: METHOD-ENV)."),
    resume: str = RESUME,
    config: Path = config_option(),
    device: str = device_option(),
) -> None:
    """Train a baseline with the same learner code: ideal, frameskip or advance decision."""
    if method not in ("ideal", "frameskip", "advance"):
        raise typer.BadParameter(f"{method!r} is not ideal, frameskip or advance", param_hint="METHOD")
    if method == "ideal" and schedule is not None:
        raise typer.BadParameter("ideal sees every step: it takes no schedule", param_hint="--schedule")
    options = {
        "env_id": env,
        "algo": algo,
        "schedule": schedule,
        "steps": steps,
        "seed": seed,
        "reward_form": reward_form,
        "method": method,
    }
    _train(None, finetune_config(config, options, resume), name, device, resume)


def _train(
    representation: str | None, cfg: FinetuneConfig, name: str | None, device: str, resume: str | None
) -> None:
    loop = prepare_finetune(representation, cfg, name=name, device=device, resume=resume)
    with progress_bar(f"{loop.config.method}-{loop.config.algo}", unit="env steps") as progress:
        result = run_finetune(loop, progress)
    _report(result)


def _report(result: FinetuneResult) -> None:
    evaluation = result.evaluation
    console.print(
        f"policy [bold]{result.artifact.ref}[/bold]: return {evaluation.mean_return:.1f} "
        f"± {evaluation.std_return:.1f} over {len(evaluation.returns)} episodes, "
        f"{result.env_steps_per_second:,.0f} env steps/s"
    )
    show_path("run", result.run.path)


def evaluate(
    ref: str = typer.Argument(..., help="Policy ref (NAME, NAME:vK, or a folder)."),
    episodes: int = typer.Option(10, "--episodes", help="Episodes to run.", callback=_positive),
    schedule: str = typer.Option(
        None,
        "--schedule",
        help=field_help(FinetuneConfig, "schedule") + " Default: the training one.",
        callback=_schedule,
    ),
    seed: int = typer.Option(10_000, "--seed", help="Episode i resets with seed SEED + i."),
    device: str = device_option(),
) -> None:
    """Return mean and std, executed steps per decision and action smoothness of a policy."""
    result = evaluate_policy(ref, episodes=episodes, schedule=schedule, seed=seed, device=device)
    table = Table("return mean", "return std", "episodes", "steps/decision", "smoothness |Δa|")
    table.add_row(
        f"{result.mean_return:.1f}",
        f"{result.std_return:.1f}",
        str(len(result.returns)),
        f"{result.mean_executed_steps:.2f}",
        f"{result.smoothness:.4f}",
    )
    console.print(table)
