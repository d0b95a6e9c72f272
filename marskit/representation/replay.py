"""Replay a policy's action sequences through a representation, open loop under the schedule.

- policy_return: the policy itself (its sequences played under the schedule);
- replay_return: at every decision the policy's sequence is projected (encoded with the states it
  would produce, decoded from s_t) and the projection is played instead; errors compound, since
  the state drifts away from where the policy would be;
- tracking_error: along the policy's own trajectory, the relative error (MSE / variance of the
  sequences) of projecting each full sequence with the states it produced: no compounding
  (`tracking_mse` is the plain mean squared error, for policies whose sequences barely vary).
An encoder conditioned on the future states needs the states a sequence would produce before it
is played: those come from a lookahead on a copy of the MuJoCo state, restored afterwards.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from marskit.envs import FragmentaryInteraction, make_env, parse_schedule
from marskit.errors import CompatibilityError
from marskit.representation.quality import Measurable, project, relative_error


def _lookahead(env: Any, obs: np.ndarray, sequence: np.ndarray) -> np.ndarray:
    """The states s_t .. s_{t+c} that `sequence` produces from the current MuJoCo state."""
    base = env.unwrapped
    if not hasattr(base, "set_state") or not hasattr(base, "data"):
        raise CompatibilityError(
            "replay with a window-conditioned encoder needs a MuJoCo environment (set_state); "
            "use a representation pretrained with encoder_condition = 'start'"
        )
    qpos, qvel = base.data.qpos.copy(), base.data.qvel.copy()
    states = [obs]
    for action in sequence:
        next_obs, *_ = base.step(action)
        states.append(next_obs)
    base.set_state(qpos, qvel)
    return np.asarray(states, dtype=np.float32)


def _states_for(rep: Measurable, env: Any, obs: np.ndarray, sequence: np.ndarray) -> np.ndarray:
    if rep.model.config.encoder_condition == "start":
        return np.repeat(obs[None].astype(np.float32), len(sequence) + 1, axis=0)
    return _lookahead(env, obs, sequence)


def _episode(rep: Measurable, policy: Any, env: Any, seed: int, projected: bool) -> dict[str, Any]:
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    tracked_u, tracked_states = [], []
    while not done:
        sequence = np.asarray(policy.act(obs), dtype=np.float32)
        if projected:
            states = _states_for(rep, env, obs, sequence)
            sequence = project(rep, sequence[None], states[None])[0]
        obs, reward, terminated, truncated, info = env.step(sequence)
        total += float(reward)
        done = terminated or truncated
        seen = np.asarray(info["observations"], dtype=np.float32)
        if not projected and len(seen) == rep.interval + 1:
            tracked_u.append(sequence)
            tracked_states.append(seen)
    return {"return": total, "actions": tracked_u, "states": tracked_states}


def replay(
    rep: Measurable, policy: Any, episodes: int = 2, seed: int = 10_000, schedule: str | None = None
) -> dict[str, float]:
    """policy_return, replay_return, kept (their ratio) and tracking_error over `episodes` episodes."""
    env_id = policy.environment.get("id")
    if not env_id:
        raise CompatibilityError("the policy's manifest names no environment id; replay needs one")
    rep.check_compatible(int(policy.environment["obs_dim"]), int(policy.environment["act_dim"]))
    if policy.sequence_length != rep.interval:
        raise CompatibilityError(
            f"the policy sends {policy.sequence_length}-step sequences, the representation "
            f"decodes {rep.interval}; replay needs the same length"
        )
    spec = schedule or policy.schedule or f"constant:{rep.interval}"
    env = FragmentaryInteraction(make_env(env_id), parse_schedule(spec), rep.interval)
    own = [_episode(rep, policy, env, seed + i, projected=False) for i in range(episodes)]
    projected = [_episode(rep, policy, env, seed + i, projected=True) for i in range(episodes)]
    env.close()
    policy_return = float(np.mean([e["return"] for e in own]))
    replay_return = float(np.mean([e["return"] for e in projected]))
    result = {"policy_return": policy_return, "replay_return": replay_return}
    result["kept"] = replay_return / policy_return if policy_return > 0 else float("nan")
    actions = [u for e in own for u in e["actions"]]
    if actions:
        u, s = np.stack(actions), np.stack([x for e in own for x in e["states"]])
        decoded = project(rep, u, s)
        result["tracking_error"] = relative_error(decoded, u)
        result["tracking_mse"] = float(np.square(decoded - u).mean())
        result["tracking_abs_decoded"] = float(np.abs(decoded).mean())
        result["tracking_abs_policy"] = float(np.abs(u).mean())
    return result
