"""History lines: their shape and their bound."""

from __future__ import annotations

import pytest

from localnav_ros.navigator.errors import NavigatorError
from localnav_ros.navigator.history import HistoryEntry, Outcome, recent_lines


def test_entries_read_as_short_outcome_lines() -> None:
    entries = [
        HistoryEntry("navigate", "3", Outcome.REACHED),
        HistoryEntry("explore", "R(1)", Outcome.FAILED, "unreachable"),
        HistoryEntry("find_new_rooms", "", Outcome.NEW_ROOM),
    ]
    assert recent_lines(entries, 5) == (
        "navigate(3): reached",
        "explore(R(1)): failed (unreachable)",
        "find_new_rooms(): new room found",
    )


def test_only_the_last_entries_are_kept_and_lines_are_single() -> None:
    lines = ["navigate(1): reached", "explore(R(0)):\n  failed", "done(): reached"]
    assert recent_lines(lines, 2) == ("explore(R(0)): failed", "done(): reached")
    assert recent_lines(lines, 0) == ()


def test_an_unknown_action_is_refused() -> None:
    with pytest.raises(NavigatorError, match="history action 'fly' is not one of navigate, explore"):
        HistoryEntry("fly", "", Outcome.FAILED)


def test_a_negative_bound_is_refused() -> None:
    with pytest.raises(NavigatorError, match="max_entries -1 is negative"):
        recent_lines([], -1)
