"""The training session behind `finetune`: one decision at a time, checkpointed at episode ends.

Every training episode resets with its own seed, derived from the run seed and the episode index,
so a run resumed from a checkpoint (always taken between episodes) replays exactly what the
uninterrupted run would have done.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import torch

from marskit.checkpoint import load_state, save_state
from marskit.evaluation import EvaluationResult, evaluate_sequences
from marskit.latent_updates import (
    REFIT_STATES,
    OnlineRepresentation,
    pad_states,
    played_sequences,
    refit_actor,
)
from marskit.learners import DDPG, PPO, TD3, PPOStep, ReplayBuffer, RolloutBuffer, off_policy_fields
from marskit.methods import to_box
from marskit.policy import Policy
from marskit.representation import Representation
from marskit.runs import ProgressCallback, Run

if TYPE_CHECKING:
    from marskit.finetune import FinetuneConfig

LOG_EVERY = 5_000  # environment steps between rows of train.csv
EVAL_SEED = 10_000_000  # evaluation episodes never share a seed with training episodes


def episode_seed(seed: int, episode: int) -> int:
    return int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])


class Session:
    """Owns the environment, the learner, its memory and the counters of one finetune run."""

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
        self.name = run.recorded()["name"]
        self.run, self.device = run, device
        space = env.action_space
        self.low, self.high = space.low.reshape(-1), space.high.reshape(-1)
        self.action_shape = space.shape
        self.obs_dim = int(np.prod(env.observation_space.shape))
        self.act_dim = int(np.prod(space.shape))
        frag = getattr(env, "frag", None)  # the executor below an adapter; none for ideal
        self.sequence_length = frag.sequence_length if frag is not None else 1
        self.single_action = frag.env.action_space if frag is not None else space
        self.learner = _make_learner(config, self.obs_dim, self.act_dim, device)
        self.rng = np.random.default_rng(np.random.SeedSequence([config.seed, 2]).generate_state(1)[0])
        self.on_policy = config.algo == "ppo"
        if self.on_policy:
            self.rollout = RolloutBuffer(config.ppo.n_steps, self.obs_dim, self.act_dim)
        else:
            self.buffer = ReplayBuffer(config.buffer_size, self._fields(), seed=config.seed + 1)
        self.env_steps = self.decisions = self.episodes = 0
        self.next_eval, self.next_log = config.eval_every, LOG_EVERY
        self.next_checkpoint = config.checkpoint_every
        self.next_representation = max(config.learning_starts, config.representation_every)
        self.returns: list[float] = []
        self.last_eval: EvaluationResult | None = None
        self.last_eval_step = -1
        self._episode_return = 0.0
        self._train_metrics: dict[str, float] = {}
        self._started = time.perf_counter()

    # -- the loop -------------------------------------------------------------------------------
    def train(self, progress: ProgressCallback | None) -> EvaluationResult:
        cfg = self.config
        obs = self._reset()
        while self.env_steps < cfg.steps:
            obs, done = self._decide(obs)
            if self.env_steps >= self.next_eval:
                self.next_eval += cfg.eval_every
                self._evaluate()
            if self.env_steps >= self.next_log:
                self.next_log += LOG_EVERY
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
        """One decision: choose, execute under the schedule, store, learn."""
        cfg = self.config
        warmup = self.env_steps < cfg.learning_starts
        if self.on_policy:
            step = self.learner.sample(obs)
            action = step.action
        elif warmup:
            action = self.rng.uniform(-1.0, 1.0, self.act_dim).astype(np.float32)
        else:
            action = self.learner.act(obs, explore=True)
        env_action = to_box(action, self.low, self.high).reshape(self.action_shape)
        next_obs, reward_sum, terminated, truncated, info = self.env.step(env_action)
        k = int(info.get("executed_steps", 1))
        rewards = np.asarray(info.get("step_rewards", [reward_sum]), dtype=np.float64)
        reward, discount = self._decision_reward(rewards, k, terminated)
        self.env_steps += k
        self.decisions += 1
        self._episode_return += float(reward_sum)
        if self.online is not None:
            self.online.record(info)
        if self.on_policy:
            self._store_on_policy(obs, step, reward, discount, next_obs, terminated, truncated)
        else:
            self._store_off_policy(obs, action, reward, next_obs, discount, info)
            if not warmup:
                for _ in range(cfg.updates_per_decision):
                    self._train_metrics = self.learner.update(
                        self.buffer.sample(self._batch_size(), self.device)
                    )
        if self.online is not None and self.env_steps >= self.next_representation:
            self.next_representation += cfg.representation_every
            self._update_representation()
        return next_obs, bool(terminated or truncated)

    def _decision_reward(self, rewards: np.ndarray, k: int, terminated: bool) -> tuple[float, float]:
        """The paper's form sums rewards and discounts by gamma per decision; the semi-MDP form
        discounts within the interval and by gamma^k across it."""
        gamma = self.config.gamma
        if self.config.reward_form == "smdp":
            reward = float(np.dot(gamma ** np.arange(len(rewards)), rewards))
            discount = gamma**k
        else:
            reward, discount = float(rewards.sum()), gamma
        return reward, 0.0 if terminated else discount

    def _store_off_policy(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        discount: float,
        info: dict[str, Any],
    ) -> None:
        row = {"obs": obs, "action": action, "reward": reward, "next_obs": next_obs, "discount": discount}
        if self.representation is not None:
            c = self.representation.interval
            row["sequence"] = info["action_sequence"].reshape(-1)
            row["states"] = pad_states(info["observations"], c + 1).reshape(-1)
        self.buffer.add(**row)

    def _store_on_policy(
        self,
        obs: np.ndarray,
        step: PPOStep,
        reward: float,
        discount: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
    ) -> None:
        """PPO: a truncated episode bootstraps from V(last state); a full rollout is learned from."""
        done = terminated or truncated
        final = float(self.learner.value(next_obs)) if truncated and not terminated else 0.0
        self.rollout.add(obs, step.raw_action, step.log_prob, step.value, reward, discount, done, final)
        if self.rollout.full:
            last_value = 0.0 if done else float(self.learner.value(next_obs))
            self._train_metrics = self.learner.update(self.rollout, last_value)
            self.rollout.clear()

    def _update_representation(self) -> None:
        assert self.online is not None
        cfg = self.config
        # a rollout is always fresh: there is nothing to re-encode
        buffer = None if self.on_policy or not cfg.reencode else self.buffer
        refit = cfg.actor_refit_steps > 0  # off-policy only (the config refuses PPO); the buffer has rows
        if refit:
            rows = self.online.rng.integers(0, len(self.buffer), min(len(self.buffer), REFIT_STATES))
            states = torch.as_tensor(self.buffer.data["obs"][rows], device=self.device)
            targets = played_sequences(self.online.representation, self.learner.actor, states)
        metrics = self.online.update(cfg.representation_steps, self.online.trainer.config.batch_size, buffer)
        if refit:
            actor = self.learner.actor
            metrics |= refit_actor(
                self.online.representation, actor, states, targets, cfg.actor_refit_steps, self.online.rng
            )
            self.learner.target_actor.load_state_dict(actor.state_dict())
        self.run.log("representation", self.env_steps, metrics)

    # -- episodes, evaluation, logs ---------------------------------------------------------------
    def _reset(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=episode_seed(self.config.seed, self.episodes))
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
            actor=self.learner.actor,
            sequence_length=self.sequence_length,
            action_low=np.asarray(single.low, np.float32),
            action_high=np.asarray(single.high, np.float32),
            environment={"id": self.config.env_id},
            schedule=None if self.config.method == "ideal" else self.config.schedule,
            representation=self.representation,
        )

    def _evaluate(self) -> EvaluationResult:
        cfg = self.config
        policy = self.policy()
        schedule = policy.schedule or "constant:1"
        seed = EVAL_SEED + cfg.seed
        result = evaluate_sequences(
            policy.act, cfg.env_id, schedule, policy.sequence_length, cfg.eval_episodes, seed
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
        }
        row.update(self._train_metrics)
        if self._train_metrics:
            self.run.log("train", self.env_steps, row)

    def _batch_size(self) -> int:
        return self.config.ddpg.batch_size if self.config.algo == "ddpg" else self.config.td3.batch_size

    def _fields(self) -> dict[str, tuple[int, ...]]:
        fields = off_policy_fields(self.obs_dim, self.act_dim)
        if self.representation is not None:
            rep = self.representation
            fields["sequence"] = (rep.interval * rep.act_dim,)
            fields["states"] = ((rep.interval + 1) * rep.obs_dim,)
        return fields

    # -- checkpoints ----------------------------------------------------------------------------
    def checkpoint(self) -> None:
        state: dict[str, Any] = {
            "learner": self.learner.state(),
            "rng": self.rng.bit_generator.state,
            "counters": {
                "env_steps": self.env_steps,
                "decisions": self.decisions,
                "episodes": self.episodes,
                "next_eval": self.next_eval,
                "next_log": self.next_log,
                "next_checkpoint": self.next_checkpoint,
                "next_representation": self.next_representation,
            },
            "returns": self.returns,
        }
        if self.on_policy:
            state["rollout"] = dict(vars(self.rollout))
        else:
            state["buffer"] = self.buffer.state()
        if self.online is not None:
            state["online"] = self.online.state()
        save_state(self.run.checkpoint, state)

    def restore(self) -> None:
        state = load_state(self.run.checkpoint)
        self.learner.load_state(state["learner"])
        self.rng.bit_generator.state = state["rng"]
        for key, value in state["counters"].items():
            setattr(self, key, int(value))
        self.returns = list(state["returns"])
        if self.on_policy:
            for key, value in state["rollout"].items():
                setattr(self.rollout, key, value)
        else:
            self.buffer.load_state(state["buffer"])
        if self.online is not None:
            self.online.load_state(state["online"])
        self.run.truncate_logs(self.env_steps)
        self._started = time.perf_counter()


def _make_learner(config: FinetuneConfig, obs_dim: int, act_dim: int, device: torch.device) -> Any:
    if config.algo == "td3":
        return TD3(obs_dim, act_dim, config.td3, device, config.seed)
    if config.algo == "ddpg":
        return DDPG(obs_dim, act_dim, config.ddpg, device, config.seed)
    return PPO(obs_dim, act_dim, config.ppo, device, config.seed)
