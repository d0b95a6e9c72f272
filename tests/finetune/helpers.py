"""Tiny but real inputs for the finetune tests: a collected Hopper dataset and a small sc-VAE."""

from __future__ import annotations

from marskit.data.collect import collect
from marskit.finetune import FinetuneConfig
from marskit.learners import DDPGConfig, PPOConfig, TD3Config
from marskit.representation import RepresentationConfig, pretrain

SMALL_NETS = {"hidden": (32, 32)}


def tiny_representation(name: str = "rep", interval: int = 8, env_id: str = "Hopper-v5") -> str:
    dataset = f"test/{env_id.split('-')[0].lower()}-random-v0"
    collect(env_id, "random", steps=1500, episodes=None, seed=0, dataset_id=dataset)
    config = RepresentationConfig(
        interval=interval, hidden=32, steps=60, batch_size=64, eval_interval=30, checkpoint_interval=60
    )
    return pretrain(dataset, config, name=name, device="cpu").ref


def small_config(**overrides) -> FinetuneConfig:
    values = dict(
        env_id="Hopper-v5",
        steps=2400,
        learning_starts=400,
        eval_every=1200,
        eval_episodes=1,
        checkpoint_every=800,
        representation_every=800,
        representation_steps=20,
    )
    values.update(overrides)
    values.setdefault("learner", SMALL_LEARNERS[values.get("algo", "td3")])
    return FinetuneConfig(**values)


SMALL_LEARNERS = {
    "td3": TD3Config(batch_size=32, **SMALL_NETS),
    "ddpg": DDPGConfig(batch_size=32, **SMALL_NETS),
    "ppo": PPOConfig(n_steps=64, minibatch_size=32, n_epochs=2, **SMALL_NETS),
}
