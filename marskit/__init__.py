"""marskit: reinforcement learning under fragmentary interaction with MARS action representations."""

from marskit.artifacts import Artifact, ArtifactStore
from marskit.data.collect import collect
from marskit.data.store import open_dataset
from marskit.envs import (
    AdvanceDecisionEnv,
    BernoulliLoss,
    Constant,
    FragmentaryInteraction,
    FrameskipEnv,
    LatentActionEnv,
    Trace,
    UniformRandom,
    make_env,
    parse_schedule,
)
from marskit.errors import (
    ArtifactError,
    CompatibilityError,
    ConfigError,
    DatasetError,
    MarskitError,
    RunError,
)
from marskit.evaluation import EvaluationResult, evaluate
from marskit.finetune import FinetuneConfig, Policy, finetune, load_policy
from marskit.representation import (
    Representation,
    RepresentationConfig,
    load_representation,
    pretrain,
)
from marskit.version import __version__

__all__ = [
    "AdvanceDecisionEnv",
    "Artifact",
    "ArtifactError",
    "ArtifactStore",
    "BernoulliLoss",
    "CompatibilityError",
    "ConfigError",
    "Constant",
    "DatasetError",
    "EvaluationResult",
    "FinetuneConfig",
    "FragmentaryInteraction",
    "FrameskipEnv",
    "LatentActionEnv",
    "MarskitError",
    "Policy",
    "Representation",
    "RepresentationConfig",
    "RunError",
    "Trace",
    "UniformRandom",
    "__version__",
    "collect",
    "evaluate",
    "finetune",
    "load_policy",
    "load_representation",
    "make_env",
    "open_dataset",
    "parse_schedule",
    "pretrain",
]
