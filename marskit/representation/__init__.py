"""The MARS representation: the sc-VAE, its loss, pretraining, and `Representation` for decoding."""

from marskit.representation.config import RepresentationConfig
from marskit.representation.model import ModelConfig, ScVAE
from marskit.representation.pretrain import pretrain, pretrain_config, pretrain_episodes
from marskit.representation.representation import Representation, load_representation
from marskit.representation.trainer import RepresentationTrainer, set_statistics

__all__ = [
    "ModelConfig",
    "Representation",
    "RepresentationConfig",
    "RepresentationTrainer",
    "ScVAE",
    "load_representation",
    "pretrain",
    "pretrain_config",
    "pretrain_episodes",
    "set_statistics",
]
