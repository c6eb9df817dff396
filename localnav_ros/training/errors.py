"""The one exception of the training subpackage."""

from __future__ import annotations

__all__ = ["TrainingError"]


class TrainingError(Exception):
    """A training, export or evaluation step cannot go on; the message names the value and the fix."""
