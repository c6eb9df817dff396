"""The one exception class of the prompting subpackage."""

from __future__ import annotations


class PromptError(ValueError):
    """A prompt cannot be built from these inputs; the message names the value and the remedy."""
