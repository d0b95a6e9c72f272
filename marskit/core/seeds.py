"""Every random stream of a run, derived from its seed in one place.

Each stream gets its own `SeedSequence` child, so adding or consuming one stream never shifts another,
and a run resumed from a checkpoint replays exactly what the uninterrupted run would have done. The
executor derives its schedule stream from each episode's reset seed (`envs.schedule_seed`), so a
schedule is fixed by the episode seed alone.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class RunSeeds:
    """The seeds of one finetune run; `RunSeeds.derive(seed)` is the only place they come from."""

    learner: int  # network initialisation, exploration noise, target smoothing noise, PPO sampling
    warmup: int  # uniformly random actions before learning starts
    replay: int  # minibatch sampling of the replay buffer
    episodes: int  # training episodes: episode i resets with `episode(i)` (and so its schedule)
    evaluation: int  # evaluation episodes: never the seed of a training episode
    representation: int  # representation updates during finetuning: batches and noise

    @classmethod
    def derive(cls, seed: int) -> RunSeeds:
        return cls(*streams(seed, len(fields(cls))))

    def episode(self, index: int) -> int:
        """The reset seed of training episode `index`."""
        return int(np.random.SeedSequence([self.episodes, index]).generate_state(1)[0])


@dataclass(frozen=True)
class PretrainSeeds:
    """The seeds of one pretraining run; `PretrainSeeds.derive(seed)` is the only place they come from."""

    weights: int  # the sc-VAE's initial weights
    split: int  # which episodes are held out for validation
    trainer: int  # minibatches and reparameterisation noise (`trainer_streams`)

    @classmethod
    def derive(cls, seed: int) -> PretrainSeeds:
        return cls(*streams(seed, len(fields(cls))))


def trainer_streams(seed: int) -> tuple[int, int]:
    """(batches, noise): the two streams of a representation trainer, in pretraining and finetuning."""
    batches, noise = streams(seed, 2)
    return batches, noise


def streams(seed: int, count: int) -> list[int]:
    """`count` independent seeds from one: the children of its `SeedSequence`."""
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(count)]
