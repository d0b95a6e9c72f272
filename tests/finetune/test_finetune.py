"""The finetune stage: MARS and the baselines train, resume exactly, and refuse misfits early."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marskit.artifacts import ArtifactStore
from marskit.errors import CompatibilityError, ConfigError, RunError
from marskit.evaluation import evaluate
from marskit.finetune import finetune, load_policy
from marskit.finetune.loop import decision_reward
from marskit.representation import RepresentationConfig, pretrain
from tests.finetune.helpers import small_config, tiny_representation


@pytest.mark.parametrize("algo", ["td3", "ddpg", "ppo"])
def test_mars_trains_with_every_learner_and_records_lineage(algo: str) -> None:
    ref = tiny_representation()
    config = small_config(algo=algo, representation_updates=True)
    result = finetune(ref, config, name=f"mars-{algo}", device="cpu")
    assert result.artifact.ref == f"mars-{algo}:v1"
    assert np.isfinite(result.evaluation.mean_return)
    chain = ArtifactStore().lineage(result.artifact.ref)
    assert [e.get("ref") or e.get("id") for e in chain] == [
        f"mars-{algo}:v1",
        "rep:v1",
        "test/hopper-random-v0",
    ]
    rows = result.run.read_log("eval")
    assert [int(r["step"]) // 1200 for r in rows] == [1, 2]
    if algo != "ppo":
        assert result.run.read_log("representation"), "Algorithm 1's representation updates ran"


@pytest.mark.parametrize("method", ["frameskip", "advance", "ideal"])
def test_baselines_train_and_act_with_their_sequence_length(method: str) -> None:
    overrides = {"method": method} | (
        {"steps": 600, "learning_starts": 200, "eval_every": 600} if method == "ideal" else {}
    )
    result = finetune(None, small_config(**overrides), name=method, device="cpu")
    policy = load_policy(result.artifact.ref)
    sequence = policy.act(np.zeros(11))
    assert sequence.shape == ((1, 3) if method == "ideal" else (8, 3))
    if method == "frameskip":
        assert np.all(sequence == sequence[0])


def test_policy_evaluation_matches_stepping_the_raw_env_by_hand() -> None:
    """Independent oracle: the raw env, stepped with the policy's sequences, gives the same return."""
    import gymnasium as gym

    finetune(None, small_config(method="frameskip"), name="fs", device="cpu")
    policy = load_policy("fs")
    report = evaluate("fs", episodes=2, seed=123)
    for episode, expected in enumerate(report.returns):
        env = gym.make("Hopper-v5")
        obs, _ = env.reset(seed=123 + episode)
        total, steps, done = 0.0, 0, False
        while not done:
            for action in policy.act(obs):
                obs, reward, terminated, truncated, _ = env.step(action)
                total += float(reward)
                steps += 1
                done = terminated or truncated
                if done:
                    break
        assert total == pytest.approx(expected, rel=1e-9)
        assert steps == report.lengths[episode]


def test_interrupted_run_resumes_to_the_same_policy() -> None:
    ref = tiny_representation()
    config = small_config(steps=3200, representation_updates=True)  # resume the online updates too
    full = finetune(ref, config, name="full", device="cpu")

    def interrupt(done: int, total: int, metrics: dict) -> None:
        if done >= 2000:
            raise KeyboardInterrupt

    with pytest.raises(RunError, match="continue with --resume") as caught:
        finetune(ref, config, name="part", device="cpu", progress=interrupt)
    run_id = str(caught.value).rsplit(" ", 1)[-1]
    resumed = finetune(None, device="cpu", resume=run_id)  # the run id alone suffices
    assert resumed.artifact.name == "part"
    a, b = full.artifact.tensors(), resumed.artifact.tensors()
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key
    assert resumed.evaluation.returns == full.evaluation.returns
    assert [r["step"] for r in resumed.run.read_log("eval")] == [r["step"] for r in full.run.read_log("eval")]


def test_misfit_representation_is_refused_before_training() -> None:
    ref = tiny_representation(interval=4)
    with pytest.raises(CompatibilityError, match=r"4-step sequences.*c_max is 8"):
        finetune(ref, small_config(), name="x", device="cpu")
    with pytest.raises(CompatibilityError, match="obs_dim"):
        finetune(ref, small_config(env_id="Walker2d-v5", schedule="constant:4"), name="x", device="cpu")
    assert not ArtifactStore().versions("x")


@pytest.mark.parametrize(
    ("form", "expected_reward", "expected_discount"),
    [("sum", 1.0 + 2.0 + 3.0, 0.9), ("smdp", 1.0 + 0.9 * 2.0 + 0.81 * 3.0, 0.9**3)],
)
def test_decision_reward_forms(form: str, expected_reward: float, expected_discount: float) -> None:
    reward, discount = decision_reward(np.array([1.0, 2.0, 3.0]), 3, False, 0.9, form)
    assert reward == pytest.approx(expected_reward)
    assert discount == pytest.approx(expected_discount)
    assert decision_reward(np.array([1.0]), 1, True, 0.9, form)[1] == 0.0


def test_policy_artifact_acts_with_json_and_safetensors_alone() -> None:
    """The recipe of docs/artifacts.md: numpy-only acting gives the same sequence as load_policy."""
    import hashlib
    import json

    from safetensors.numpy import load_file

    artifact = finetune(None, small_config(method="frameskip"), name="fs", device="cpu").artifact
    folder = artifact.path
    manifest = json.loads((folder / "manifest.json").read_text())
    for name, digest in manifest["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest
    config = json.loads((folder / "config.json").read_text())
    tensors = load_file(folder / "model.safetensors")
    obs = np.linspace(-0.5, 0.5, 11).astype(np.float32)
    x = obs
    layers = sorted({int(k.split(".")[2]) for k in tensors if k.startswith("actor.net.")})
    for i, layer in enumerate(layers):
        x = x @ tensors[f"actor.net.{layer}.weight"].T + tensors[f"actor.net.{layer}.bias"]
        x = np.maximum(x, 0) if i < len(layers) - 1 else np.tanh(x)
    low, high = np.array(config["action_low"]), np.array(config["action_high"])
    expected = np.repeat((low + (x + 1) / 2 * (high - low))[None], config["sequence_length"], axis=0)
    np.testing.assert_allclose(load_policy("fs").act(obs), expected, rtol=1e-5, atol=1e-6)


def _interrupted_run(ref: str | None, config, name: str) -> str:
    def interrupt(done: int, total: int, metrics: dict) -> None:
        raise KeyboardInterrupt

    with pytest.raises(RunError, match="continue with --resume") as caught:
        finetune(ref, config, name=name, device="cpu", progress=interrupt)
    return str(caught.value).rsplit(" ", 1)[-1]


def test_resume_refuses_changed_settings_and_a_finished_run() -> None:
    config = small_config(method="frameskip", steps=800, eval_every=800)
    run_id = _interrupted_run(None, config, "fs")
    with pytest.raises(ConfigError, match=r"started with steps=800"):
        finetune(None, config.replace(steps=1600), device="cpu", resume=run_id)
    with pytest.raises(ConfigError, match="makes the artifact 'fs'"):
        finetune(None, name="other", device="cpu", resume=run_id)
    assert finetune(None, config, device="cpu", resume=run_id).artifact.ref == "fs:v1"  # same values: fine
    with pytest.raises(RunError, match="has finished; it made fs:v1"):
        finetune(None, device="cpu", resume=run_id)
    assert ArtifactStore().versions("fs") == [1]


def test_resume_keeps_the_representation_version_it_started_with() -> None:
    ref = tiny_representation()
    run_id = _interrupted_run(ref, small_config(), "mars")
    small = RepresentationConfig(hidden=32, steps=10, batch_size=64, eval_interval=10, checkpoint_interval=10)
    pretrain("test/hopper-random-v0", small, name="rep", device="cpu")  # rep:v2: the run keeps rep:v1
    loop_rep = finetune(None, device="cpu", resume=run_id).artifact.manifest["parents"][0]
    assert loop_rep["ref"] == "rep:v1"
    run_id = _interrupted_run("rep:v1", small_config(), "mars")
    (ArtifactStore().resolve("rep:v1") / "manifest.json").unlink()
    with pytest.raises(RunError, match="started with rep:v1, which cannot be loaded now"):
        finetune(None, device="cpu", resume=run_id)


def test_train_logs_carry_decoded_action_statistics_and_hparams() -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    result = finetune(tiny_representation(), small_config(log_every=800), name="m", device="cpu")
    rows = result.run.read_log("train")
    assert [int(r["step"]) // 800 for r in rows] == [1, 2, 3]
    for row in rows:
        assert 0.0 < row["decoded/abs_action"] <= 1.0 and 0.0 <= row["decoded/share_above_0.8"] <= 1.0
    events = EventAccumulator(str(result.run.path / "tensorboard"))
    events.Reload()
    assert {"train/decoded/abs_action", "train/losses/critic", "eval/return_mean"} <= set(
        events.Tags()["scalars"]
    )
    assert events.PluginTagToContent("hparams"), "the run's settings are in tensorboard's hparams view"
