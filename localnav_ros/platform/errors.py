"""The platform subpackage's exception class."""

from __future__ import annotations


class PlatformError(ValueError):
    """A platform limit or bridge setting outside the range the robot can use."""
