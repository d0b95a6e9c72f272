"""The finetune stage: an environment for the chosen method, a learner with its driver, the loop that
runs them under fragmentary interaction, optional online representation updates, the policy artifact."""

from marskit.finetune.config import METHODS, FinetuneConfig, Method
from marskit.finetune.loop import FinetuneLoop
from marskit.finetune.methods import build_env, to_box
from marskit.finetune.policy import Policy, load_policy, policy_from_artifact, sequence_policy
from marskit.finetune.stage import FinetuneResult, finetune, finetune_config, prepare_finetune, run_finetune

__all__ = [
    "METHODS",
    "FinetuneConfig",
    "FinetuneLoop",
    "FinetuneResult",
    "Method",
    "Policy",
    "build_env",
    "finetune",
    "finetune_config",
    "load_policy",
    "policy_from_artifact",
    "prepare_finetune",
    "run_finetune",
    "sequence_policy",
    "to_box",
]
