"""Versioned, hash-verified artifacts with lineage. Knows nothing of models: tensors, JSON and files."""

from marskit.artifacts.hashing import folder_fingerprint, sha256_file
from marskit.artifacts.store import Artifact, ArtifactStore

__all__ = ["Artifact", "ArtifactStore", "folder_fingerprint", "sha256_file"]
