"""Evaluation under fragmentary interaction: returns, executed steps per decision, smoothness.

Every method is evaluated the same way: its deterministic policy sends an action sequence at each
observation and a fresh, seeded executor plays it under the schedule. An ideal (every-step) policy
under a schedule holds its one action for the whole interval, which is what a real channel does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from marskit.core.device import resolve_device
from marskit.envs import FragmentaryInteraction, make_env, parse_schedule

SequencePolicy = Callable[[np.ndarray], np.ndarray]
"""obs (obs_dim,) -> action sequence (L, act_dim)."""


@dataclass(frozen=True)
class EvaluationResult:
    """What `marskit evaluate` reports: per-episode returns and their summary."""

    returns: list[float]
    lengths: list[int]
    mean_return: float
    std_return: float
    mean_executed_steps: float  # environment steps per decision
    smoothness: float  # mean |a_{i+1} - a_i| over consecutive executed actions (lower is smoother)

    def as_dict(self) -> dict:
        return asdict(self)


def evaluate_sequences(
    act: SequencePolicy,
    env_id: str,
    schedule: str,
    sequence_length: int,
    episodes: int,
    seed: int,
) -> EvaluationResult:
    """Run `episodes` episodes of a sequence policy; episode i resets with seed `seed + i`."""
    env = FragmentaryInteraction(make_env(env_id), parse_schedule(schedule), sequence_length)
    returns, lengths, executed, jumps = [], [], [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        total, steps, actions = 0.0, 0, []
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += float(reward)
            steps += info["executed_steps"]
            executed.append(info["executed_steps"])
            actions.append(info["executed_actions"])
            done = terminated or truncated
        returns.append(total)
        lengths.append(steps)
        played = np.concatenate(actions)
        if len(played) > 1:
            jumps.append(np.abs(np.diff(played, axis=0)).mean(axis=1))
    env.close()
    smooth = float(np.concatenate(jumps).mean()) if jumps else 0.0
    return EvaluationResult(
        returns=returns,
        lengths=lengths,
        mean_return=float(np.mean(returns)),
        std_return=float(np.std(returns)),
        mean_executed_steps=float(np.mean(executed)),
        smoothness=smooth,
    )


def evaluate(
    ref: str | Path,
    *,
    episodes: int = 10,
    schedule: str | None = None,
    seed: int = 10_000,
    device: str = "cpu",
) -> EvaluationResult:
    """Evaluate a policy artifact; `schedule` defaults to the one it was trained under."""
    from marskit.finetune.policy import load_policy

    policy = load_policy(ref, device=resolve_device(device))
    spec = schedule or policy.schedule or "constant:1"
    return evaluate_sequences(
        policy.act, policy.environment["id"], spec, policy.sequence_length, episodes, seed
    )
