"""Optional dependencies: importing one that is missing raises one error naming the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

from marskit.errors import MissingExtraError

__all__ = ["EXTRAS", "MissingExtraError", "available", "install_hint", "require"]

EXTRAS = {
    "matplotlib": "plot",
    "tensorboard": "tensorboard",
    "gymnasium_robotics": "maze",
    "huggingface_hub": "hub",
}
"""The top-level module of each optional dependency and the extra (`marskit[EXTRA]`) that brings it."""


def install_hint(module: str) -> str:
    return f'pip install "marskit[{EXTRAS[module]}]"'


def require(module: str, needed_for: str) -> ModuleType:
    """Import an optional dependency, or raise MissingExtraError saying which extra brings it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(
            f"{needed_for} needs {module}, which is not installed: {install_hint(module)}"
        ) from None


def available(module: str) -> bool:
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True
