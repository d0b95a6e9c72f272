"""marskit: reinforcement learning under fragmentary interaction with MARS action representations."""

__version__ = "0.1.0"

from marskit.artifacts import Artifact, ArtifactStore
from marskit.errors import (
    ArtifactError,
    CompatibilityError,
    ConfigError,
    DatasetError,
    MarskitError,
    RunError,
)

__all__ = [
    "Artifact",
    "ArtifactError",
    "ArtifactStore",
    "CompatibilityError",
    "ConfigError",
    "DatasetError",
    "MarskitError",
    "RunError",
    "__version__",
]
