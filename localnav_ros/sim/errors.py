"""The simulator's one exception class."""

from __future__ import annotations


class SimError(Exception):
    """A simulator input or request that cannot be served (bad seed range, unreachable goal, bad file).

    The message names the offending value and, where there is one, the remedy.
    """
