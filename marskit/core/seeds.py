"""Every random stream of a finetune run, derived from the run seed in one place.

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
        children = np.random.SeedSequence(seed).spawn(len(fields(cls)))
        return cls(*(int(child.generate_state(1)[0]) for child in children))

    def episode(self, index: int) -> int:
        """The reset seed of training episode `index`."""
        return int(np.random.SeedSequence([self.episodes, index]).generate_state(1)[0])
