"""Errors of the node runtime."""


class RuntimeGraphError(Exception):
    """A node, topic, parameter or parameter file is used in a way the graph cannot honour."""
