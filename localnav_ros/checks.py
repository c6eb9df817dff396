"""The range check every config dataclass runs on its fields, for every stage alike.

A negative stop distance, a timeout written in milliseconds, a top_p of 2 or a NaN speed must fail
at start-up with one line a person can act on, not misbehave later; each config dataclass checks
its fields in `__post_init__`, so every way of building it (ROS parameters, YAML, code) is checked.
"""

from __future__ import annotations

import math

__all__ = ["check_range"]


def check_range(name: str, value: float, low: float, high: float = math.inf, unit: str = "", *,
                low_open: bool = False, high_open: bool = False, hint: str = "",
                error: type[Exception] = ValueError) -> None:
    """Refuse a value outside [low, high] (an open end with low_open / high_open), NaN and inf
    included, raising `error` (each subpackage passes its own class) with the parameter's name,
    its value, the range to set it in and the hint (another way to get what was meant)."""
    above = value > low if low_open else value >= low
    below = value < high if high_open else value <= high
    if not (math.isfinite(value) and above and below):
        if math.isinf(high):
            bounds = f"{'above' if low_open else 'at least'} {low:g}"
        else:
            bounds = f"within {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        raise error(f"{name}={value:g} is out of range: set it {bounds}{' ' + unit if unit else ''}"
                    f"{'; ' + hint if hint else ''}")
