"""`inspect --policy`: a real (tiny) frameskip policy replayed through a real (tiny) representation."""

from __future__ import annotations

import math

import pytest

from marskit import FinetuneConfig, evaluate, finetune, load_policy, load_representation
from marskit.data.collect import collect
from marskit.learners import TD3Config
from marskit.representation import RepresentationConfig, pretrain
from marskit.representation.replay import replay


@pytest.mark.slow
def test_replay_reports_the_policy_return_and_the_projection() -> None:
    collect("Hopper-v5", "random", steps=1200, episodes=None, seed=0, dataset_id="test/hopper-r-v0")
    config = RepresentationConfig(
        hidden=32,
        steps=60,
        batch_size=64,
        eval_interval=30,
        checkpoint_interval=60,
    )
    rep_ref = pretrain("test/hopper-r-v0", config, name="rep", device="cpu").ref
    values = dict(env_id="Hopper-v5", method="frameskip", schedule="constant:8", steps=1600)
    values.update(learning_starts=400, eval_every=1600, eval_episodes=1, checkpoint_every=800)
    result = finetune(
        None, FinetuneConfig(**values, learner=TD3Config(batch_size=32, hidden=(32, 32))), name="fs"
    )
    policy = load_policy(result.artifact.ref)
    rep = load_representation(rep_ref)
    report = replay(rep, policy, episodes=2, seed=10_000)
    own = evaluate(result.artifact.ref, episodes=2, seed=10_000)  # an independent run of the policy
    assert report["policy_return"] == pytest.approx(own.mean_return, rel=1e-6)
    assert report["replay_return"] != report["policy_return"]
    assert 0.0 < report["tracking_mse"] <= 4.0 and report["tracking_error"] > 0
    assert math.isnan(report["kept"]) == (report["policy_return"] <= 0)
    assert 0.0 <= report["tracking_abs_decoded"] <= 1.0
