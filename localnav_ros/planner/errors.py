"""The planner subpackage's one exception class.

Raised for a bad policy file, inputs of the wrong shape or units, and unusable planner
configuration; each message holds the offending value and the remedy.
"""

from __future__ import annotations


class PlannerError(Exception):
    """A planner component got input or configuration it cannot use."""
