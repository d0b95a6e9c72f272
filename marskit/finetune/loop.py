"""The finetune loop: one decision at a time, for any learner, checkpointed at episode ends.

The loop owns the environment, the counters, evaluations, logs and checkpoints; how the learner
chooses, stores and learns is its driver's business (`marskit.learners.drivers`), so nothing here
depends on the learner family. Every training episode resets with its own seed (`RunSeeds.episode`),
so a run resumed from a checkpoint replays exactly what the uninterrupted run would have done.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from marskit.core.checkpoint import load_state, save_state
from marskit.core.runs import ProgressCallback, Run
from marskit.core.seeds import RunSeeds
from marskit.evaluation import EvaluationResult, evaluate_sequences
from marskit.finetune.config import FinetuneConfig
from marskit.finetune.methods import to_box
from marskit.finetune.online import OnlineRepresentation
from marskit.finetune.policy import Policy
from marskit.learners import DriverSettings, Transition, learner_spec
from marskit.representation import Representation

RECENT_STATES = 256  # decision states kept for the decoded-action statistics of train.csv
COUNTERS = (
    "env_steps",
    "decisions",
    "episodes",
    "next_eval",
    "next_log",
    "next_checkpoint",
    "next_representation",
)


def decision_reward(
    rewards: np.ndarray, k: int, terminated: bool, gamma: float, form: str
) -> tuple[float, float]:
    """(R, discount) of one decision of k steps. The paper's form sums the rewards and discounts by
    gamma per decision; the semi-MDP form discounts within the interval and by gamma^k across it."""
    if form == "smdp":
        reward, discount = float(np.dot(gamma ** np.arange(len(rewards)), rewards)), gamma**k
    else:
        reward, discount = float(rewards.sum()), gamma
    return reward, 0.0 if terminated else discount


class FinetuneLoop:
    """One finetune run in memory: environment, driver, optional online representation, counters."""

    def __init__(
        self,
        config: FinetuneConfig,
        env: gym.Env,
        representation: Representation | None,
        online: OnlineRepresentation | None,
        run: Run,
        device: torch.device,
    ) -> None:
        self.config, self.env, self.representation, self.online = config, env, representation, online
        self.run, self.device = run, device
        self.name = run.recorded()["name"]
        self.seeds = RunSeeds.derive(config.seed)
        space = env.action_space
        self.low, self.high, self.action_shape = space.low.reshape(-1), space.high.reshape(-1), space.shape
        frag = getattr(env, "frag", None)  # the executor below an adapter; none for ideal
        self.sequence_length = frag.sequence_length if frag is not None else 1
        self.single_action = frag.env.action_space if frag is not None else space
        settings = DriverSettings(
            obs_dim=int(np.prod(env.observation_space.shape)),
            act_dim=int(np.prod(space.shape)),
            learning_starts=config.learning_starts,
            buffer_size=config.buffer_size,
            updates_per_decision=config.updates_per_decision,
            replay_seed=self.seeds.replay,
            warmup_seed=self.seeds.warmup,
        )
        self.driver = learner_spec(config.algo).build(config.learner, device, self.seeds.learner, settings)
        self.env_steps = self.decisions = self.episodes = 0
        self.next_eval, self.next_log = config.eval_every, config.log_every
        self.next_checkpoint = config.checkpoint_every
        self.next_representation = max(config.learning_starts, config.representation_every)
        self.returns: list[float] = []
        self.last_eval: EvaluationResult | None = None
        self.last_eval_step = -1
        self._episode_return = 0.0
        self._train_metrics: dict[str, float] = {}
        self._recent: deque[np.ndarray] = deque(maxlen=RECENT_STATES)
        self._started = time.perf_counter()

    def train(self, progress: ProgressCallback | None) -> EvaluationResult:
        cfg = self.config
        obs = self._reset()
        while self.env_steps < cfg.steps:
            obs, done = self._decide(obs)
            if self.env_steps >= self.next_eval:
                self.next_eval += cfg.eval_every
                self._evaluate()
            if self.env_steps >= self.next_log:
                self.next_log += cfg.log_every
                self._log_train()
            if progress is not None:
                shown = {"return": self.last_eval.mean_return} if self.last_eval else {}
                progress(min(self.env_steps, cfg.steps), cfg.steps, shown)
            if done:
                self._end_episode()
                obs = self._reset()
        if self.last_eval is not None and self.last_eval_step == self.env_steps:
            return self.last_eval
        return self._evaluate()

    def _decide(self, obs: np.ndarray) -> tuple[np.ndarray, bool]:
        """One decision: choose, execute under the schedule, let the driver store and learn."""
        cfg = self.config
        action = self.driver.act(obs, self.env_steps)
        if self.representation is not None:
            self._recent.append(obs)
        env_action = to_box(action, self.low, self.high).reshape(self.action_shape)
        next_obs, reward_sum, terminated, truncated, info = self.env.step(env_action)
        k = int(info.get("executed_steps", 1))
        rewards = np.asarray(info.get("step_rewards", [reward_sum]), dtype=np.float64)
        reward, discount = decision_reward(rewards, k, terminated, cfg.gamma, cfg.reward_form)
        transition = Transition(obs, action, reward, discount, next_obs, bool(terminated), bool(truncated))
        metrics = self.driver.observe(transition, self.env_steps)
        if metrics is not None:
            self._train_metrics = metrics
        self.env_steps += k
        self.decisions += 1
        self._episode_return += float(reward_sum)
        if self.online is not None:
            self.online.record(info)
            if self.env_steps >= self.next_representation:
                self.next_representation += cfg.representation_every
                self.run.log("representation", self.env_steps, self.online.update(cfg.representation_steps))
        return next_obs, bool(terminated or truncated)

    def _reset(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=self.seeds.episode(self.episodes))
        if self.online is not None:
            self.online.start_episode(obs)
        self._episode_return = 0.0
        return obs

    def _end_episode(self) -> None:
        self.episodes += 1
        self.returns.append(self._episode_return)
        if self.env_steps >= self.next_checkpoint:
            self.next_checkpoint += self.config.checkpoint_every
            self.checkpoint()

    def policy(self) -> Policy:
        single = self.single_action
        return Policy(
            method=self.config.method,
            actor=self.driver.learner.actor,
            sequence_length=self.sequence_length,
            action_low=np.asarray(single.low, np.float32),
            action_high=np.asarray(single.high, np.float32),
            environment={"id": self.config.env_id},
            schedule=None if self.config.method == "ideal" else self.config.schedule,
            representation=self.representation,
        )

    def _evaluate(self) -> EvaluationResult:
        cfg, policy = self.config, self.policy()
        result = evaluate_sequences(
            policy.act,
            cfg.env_id,
            policy.schedule or "constant:1",
            policy.sequence_length,
            cfg.eval_episodes,
            self.seeds.evaluation % 2**31,
        )
        self.last_eval, self.last_eval_step = result, self.env_steps
        row = {
            "return_mean": result.mean_return,
            "return_std": result.std_return,
            "smoothness": result.smoothness,
            "executed_steps": result.mean_executed_steps,
        }
        self.run.log("eval", self.env_steps, row)
        return result

    def _log_train(self) -> None:
        elapsed = max(time.perf_counter() - self._started, 1e-9)
        recent = self.returns[-10:]
        row = {
            "episode_return": float(np.mean(recent)) if recent else 0.0,
            "episodes": float(self.episodes),
            "decisions": float(self.decisions),
            "env_steps_per_second": self.env_steps / elapsed,
            **self._train_metrics,
        }
        if self.representation is not None:
            row.update(self._decoded_statistics())
        self.run.log("train", self.env_steps, row)

    def _decoded_statistics(self) -> dict[str, float]:
        """How strong the sequences are that the actor's latent actions decode to, on recent states."""
        assert self.representation is not None
        if not self._recent:
            return {}
        with torch.no_grad():
            states = torch.as_tensor(np.stack(self._recent), dtype=torch.float32, device=self.device)
            decoded = self.representation.decode_tensor(states, self.driver.learner.actor(states))
        return {
            "decoded/abs_action": float(decoded.abs().mean()),
            "decoded/share_above_0.8": float((decoded.abs() > 0.8).float().mean()),
        }

    # -- checkpoints ----------------------------------------------------------------------------
    def checkpoint(self) -> None:
        state: dict[str, Any] = {
            "driver": self.driver.state(),
            "counters": {name: getattr(self, name) for name in COUNTERS},
            "returns": self.returns,
        }
        if self.online is not None:
            state["online"] = self.online.state()
        save_state(self.run.checkpoint, state)

    def restore(self) -> None:
        state = load_state(self.run.checkpoint)
        self.driver.load_state(state["driver"])
        for key, value in state["counters"].items():
            setattr(self, key, int(value))
        self.returns = list(state["returns"])
        if self.online is not None:
            self.online.load_state(state["online"])
        self.run.truncate_logs(self.env_steps)
        self._started = time.perf_counter()
