"""Exceptions that the library raises on bad input; the CLI prints them as one line and exits 1."""

from __future__ import annotations


class MarskitError(Exception):
    """Base of every error a user can cause and fix; the message says what was wrong and what to do."""


class ConfigError(MarskitError, ValueError):
    """A configuration value, file or option is invalid."""


class ArtifactError(MarskitError):
    """An artifact is missing, corrupt, tampered with, or from a newer marskit."""


class DatasetError(MarskitError):
    """A dataset is missing, corrupt, empty, or does not fit the requested use."""


class CompatibilityError(MarskitError):
    """Two parts do not fit: a representation and an environment, a policy and a schedule, ..."""


class RunError(MarskitError):
    """A run folder cannot be created, resumed or written."""


class MissingExtraError(MarskitError):
    """An optional dependency is not installed; the message names the `pip install "marskit[EXTRA]"`."""
