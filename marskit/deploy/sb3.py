"""stable-baselines3 models as marskit policy artifacts, so `evaluate`, `export` and `--video` take them.

SB3's deterministic actors are the same MLP as marskit's `Actor` (Linear and ReLU layers, tanh at the
end, actions in [-1, 1] mapped affinely onto the env's box): TD3 and DDPG keep it as
`actor.mu.{0,2,4,...}`, SAC as `actor.latent_pi.{0,2,...}` then `actor.mu` (its deterministic action
is tanh of the mean). The weights are renamed into marskit's `net.{i}` layout; nothing is pickled.
PPO is refused: its actor uses tanh between layers and no squashing, which marskit's actors do not.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from marskit.artifacts import Artifact, ArtifactStore
from marskit.envs import describe_spaces, make_env, parse_schedule
from marskit.errors import CompatibilityError, ConfigError
from marskit.finetune.policy import policy_tensors
from marskit.learners.networks import actor_from_tensors
from marskit.representation import Representation, load_representation

METHODS = ("mars", "frameskip", "advance", "ideal")


def from_sb3(
    model: Any,
    *,
    env_id: str,
    name: str,
    method: str = "mars",
    representation: str | Representation | None = None,
    schedule: str | None = None,
    store: ArtifactStore | None = None,
) -> Artifact:
    """Save an SB3 TD3, DDPG or SAC model trained in marskit's `method` env as a policy artifact.

    `representation` (a ref or a loaded `Representation` with its artifact) is the one the model's
    `LatentActionEnv` decoded through; it becomes the policy's parent, as for `marskit finetune`.
    """
    actor = sb3_actor_tensors(model)
    config = {
        "source": "stable-baselines3",
        "algo": type(model).__name__,
        "num_timesteps": int(getattr(model, "num_timesteps", 0)),
        "env_id": env_id,
        "schedule": schedule,
        "method": method,
    }
    return save_actor_policy(
        actor,
        env_id=env_id,
        name=name,
        method=method,
        algo=f"sb3-{type(model).__name__.lower()}",
        representation=representation,
        schedule=schedule,
        config=config,
        store=store,
    )


def sb3_actor_tensors(model: Any) -> dict[str, torch.Tensor]:
    """The deterministic actor of an SB3 TD3/DDPG/SAC model, renamed into marskit's `Actor` layout."""
    actor = getattr(getattr(model, "policy", None), "actor", None)
    if actor is None or not hasattr(actor, "mu"):
        raise CompatibilityError(
            f"{type(model).__name__} has no deterministic actor (policy.actor.mu); "
            "save a TD3, DDPG or SAC model"
        )
    if type(actor.features_extractor).__name__ != "FlattenExtractor":
        raise CompatibilityError("only SB3's default FlattenExtractor (MlpPolicy) can be converted")
    if getattr(actor, "activation_fn", nn.ReLU) is not nn.ReLU:
        raise CompatibilityError("marskit's actors use ReLU between layers; train with activation_fn=nn.ReLU")
    if getattr(actor, "use_sde", False):
        raise CompatibilityError("a SAC actor with gSDE cannot be converted; train with use_sde=False")
    state = {k: v.detach().cpu().clone() for k, v in actor.state_dict().items()}
    if isinstance(actor.mu, nn.Sequential):  # TD3 and DDPG: mu ends with its Tanh
        return {f"net.{k[len('mu.') :]}": v for k, v in state.items() if k.startswith("mu.")}
    hidden = {f"net.{k[len('latent_pi.') :]}": v for k, v in state.items() if k.startswith("latent_pi.")}
    last = len(actor.latent_pi)  # SAC: latent_pi's layers, then mu (tanh is applied by the Actor)
    return {**hidden, f"net.{last}.weight": state["mu.weight"], f"net.{last}.bias": state["mu.bias"]}


def save_actor_policy(
    actor: dict[str, torch.Tensor],
    *,
    env_id: str,
    name: str,
    method: str,
    algo: str,
    representation: str | Representation | None = None,
    schedule: str | None = None,
    config: dict[str, Any] | None = None,
    store: ArtifactStore | None = None,
) -> Artifact:
    """A policy artifact from actor weights (marskit's `Actor` layout), like `finetune` writes one."""
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if (method == "ideal") != (schedule is None):
        raise ConfigError("give a schedule for mars, frameskip and advance, and none for ideal")
    rep = _representation(representation) if method == "mars" else None
    if method != "mars" and representation is not None:
        raise ConfigError(f"method {method!r} takes no representation")
    environment = describe_spaces(make_env(env_id), env_id)
    length = rep.interval if rep is not None else 1 if schedule is None else parse_schedule(schedule).c_max
    obs_dim, act_dim = int(environment["obs_dim"]), int(environment["act_dim"])
    if rep is not None:
        rep.check_compatible(obs_dim, act_dim)
    outputs = {"mars": rep.latent_dim + 1 if rep else 0, "advance": length * act_dim}.get(method, act_dim)
    _check_actor(actor, obs_dim, outputs, method)
    model_config = {
        "method": method,
        "algo": algo,
        "sequence_length": int(length),
        "action_low": environment["action_low"],
        "action_high": environment["action_high"],
        "schedule": schedule,
        "representation": None if rep is None else rep.model_config(),
    }
    parents = [] if rep is None or rep.artifact is None else [rep.artifact.as_parent()]
    artifact = (store or ArtifactStore()).save(
        kind="policy",
        name=name,
        tensors=policy_tensors(actor, rep),
        model_config=model_config,
        config=config or {"algo": algo, "env_id": env_id, "schedule": schedule, "method": method},
        metrics={},
        environment=environment,
        parents=parents,
    )
    return artifact


def _check_actor(actor: dict[str, torch.Tensor], obs_dim: int, outputs: int, method: str) -> None:
    """Refuse weights that would save but not act: the wrong input or output size for the method."""
    net = actor_from_tensors(actor)
    first = next(m for m in net.modules() if isinstance(m, nn.Linear))
    last = [m for m in net.modules() if isinstance(m, nn.Linear)][-1]
    if (first.in_features, last.out_features) != (obs_dim, outputs):
        raise CompatibilityError(
            f"the actor maps {first.in_features} -> {last.out_features} but a {method} policy for this "
            f"environment maps {obs_dim} -> {outputs}; was the model trained in that method's env?"
        )


def _representation(representation: str | Representation | None) -> Representation:
    if representation is None:
        raise ConfigError("a mars policy needs the representation its LatentActionEnv decoded through")
    if isinstance(representation, Representation):
        return representation
    return load_representation(representation)
