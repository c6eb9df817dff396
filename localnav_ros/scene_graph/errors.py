"""The scene-graph subpackage's one exception class."""

from __future__ import annotations


class SceneGraphError(Exception):
    """Bad input to the scene-graph builder or a graph that cannot be read or written.

    The message names the offending value and what to do about it.
    """
