"""The navigator subpackage's one exception class.

Raised for unusable navigator configuration; the message holds the offending value and the
remedy. Bad decisions and unreachable goals are not errors: they go into the history.
"""

from __future__ import annotations


class NavigatorError(Exception):
    """The navigator got configuration it cannot use."""
