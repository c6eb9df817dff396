"""Short history lines of the last actions and their outcomes, for the prompt.

The navigator knows what happened to each action and sends the lines in DecisionRequest.history
(oldest first, e.g. "navigate(3): reached"); this module is the one place their shape is written
and the one that bounds how many reach the VLM, so a long episode cannot crowd out the scene graph.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from localnav_ros.navigator.errors import NavigatorError
from localnav_ros.vocab import ACTIONS


class Outcome(str, Enum):
    """What came of an action."""

    REACHED = "reached"
    FAILED = "failed"
    NEW_ROOM = "new room found"
    NO_NEW_ROOM = "no new room found"
    INVALID = "invalid"
    REJECTED = "rejected"


@dataclass(frozen=True)
class HistoryEntry:
    """One past action: its name, its argument as the VLM wrote it ('' for none), and its outcome.

    Attributes:
        action: one of ACTIONS.
        argument: e.g. "3" for navigate(3), "R(1)" for explore(R(1)), "" for find_new_rooms().
        outcome: what came of it.
        detail: an optional short reason (e.g. "unreachable"), appended after the outcome.
    """

    action: str
    argument: str
    outcome: Outcome
    detail: str = ""

    def __post_init__(self) -> None:
        """Reject an action outside the paper's action space."""
        if self.action not in ACTIONS:
            raise NavigatorError(f"history action {self.action!r} is not one of {', '.join(ACTIONS)}")

    def line(self) -> str:
        """The entry as one short line, e.g. 'navigate(3): failed (unreachable)'."""
        text = f"{self.action}({self.argument}): {self.outcome.value}"
        return f"{text} ({self.detail})" if self.detail else text


def recent_lines(history: Sequence[HistoryEntry | str], max_entries: int) -> tuple[str, ...]:
    """The last max_entries history lines, oldest first, each on one line."""
    if max_entries < 0:
        raise NavigatorError(f"max_entries {max_entries} is negative; use 0 to leave history out")
    lines = [h.line() if isinstance(h, HistoryEntry) else " ".join(str(h).split()) for h in history]
    return tuple(lines[-max_entries:]) if max_entries else ()
