"""Turns a model's free-text answer into one action of the paper's action space.

Answers come from models with and without the grammar (cloud teachers, an unconstrained
student during RL), so the parser is lenient where the paper's own examples differ and
strict where it matters: it accepts `navigate(6)`, `navigate(O(6))`, `navigate(O6)`,
`navigate(appliances_O(6))`, `explore(R(1))`, `explore(1)`, `find_new_rooms()` and `done()`,
junk around the tags, any letter case in tags and verbs, and a missing closing tag; it
checks ids against the prompt's valid sets. It never raises: a malformed answer comes back
as an invalid ParsedAnswer whose reason the navigator feeds back to the model. A target check's
answer (parse_check) is yes or no.
"""

from __future__ import annotations

import re
from collections.abc import Collection
from dataclasses import dataclass

from localnav_ros.vocab import ARGUMENT_FREE_ACTIONS, CHECK_ANSWERS

__all__ = ["ParsedAnswer", "parse_answer", "parse_check"]

_CALL_START = re.compile(r"\s*([A-Za-z_]+)\s*\(")
# An optional category label ("appliances_"), an optional kind letter, the id, with or
# without the kind's own parentheses: 6, O6, O(6), appliances_O(6), R(1).
_ARGUMENT = re.compile(
    r"\s*(?:[A-Za-z][A-Za-z0-9_ ]*_)?(?:(?P<kind>[ORor])\s*)?(?P<open>\(\s*)?(?P<id>\d{1,10})"
    r"\s*(?P<close>\))?\s*"
)
_EXPECTED_KIND = {"navigate": ("O", "object"), "explore": ("R", "room")}


@dataclass(frozen=True)
class ParsedAnswer:
    """The action an answer names, or why it names none.

    Attributes:
        action: "navigate", "explore", "find_new_rooms" or "done"; "" when invalid.
        argument: The id as decimal text for navigate/explore; "" otherwise.
        valid: Whether the answer names an allowed action.
        invalid_reason: Why not, "" when valid.
        history: The HISTORY section's text ("" when absent).
        reasoning: The REASONING section's text ("" when absent).
    """

    action: str
    argument: str
    valid: bool
    invalid_reason: str
    history: str = ""
    reasoning: str = ""


def _invalid(reason: str, history: str, reasoning: str) -> ParsedAnswer:
    return ParsedAnswer("", "", False, reason, history, reasoning)


def _section(text: str, tag: str) -> str | None:
    """The text of the last <tag> section, up to its closing tag, the next tag or the end."""
    openings = list(re.finditer(rf"<\s*{tag}\s*>", text, re.IGNORECASE))
    if not openings:
        return None
    start = openings[-1].end()
    end = re.compile(r"<\s*/?\s*[A-Za-z]+\s*>").search(text, start)
    return text[start : end.start() if end else len(text)].strip()


def _format_ids(ids: Collection[int]) -> str:
    shown = sorted(ids)[:20]
    more = f" and {len(ids) - 20} more" if len(ids) > 20 else ""
    return "[" + ", ".join(str(i) for i in shown) + "]" + more


def _parse_action(
    content: str, valid_object_ids: Collection[int], valid_room_ids: Collection[int]
) -> tuple[str, str, str]:
    """(action, argument, invalid_reason) for the ACTION section's content."""
    call = _CALL_START.match(content)
    if call is None:
        return "", "", f"ACTION {content[:80]!r} is not a call like navigate(6) or done()"
    depth, end = 1, call.end()
    while end < len(content) and depth:
        depth += {"(": 1, ")": -1}.get(content[end], 0)
        end += 1
    if depth:
        return "", "", f"ACTION {content[:80]!r} has unbalanced parentheses"
    # The first call counts; text after it (a missing closing tag's junk) is ignored.
    verb, argument_text = call.group(1).lower(), content[call.end() : end - 1]
    if verb in ARGUMENT_FREE_ACTIONS:
        if argument_text.strip():
            return "", "", f"{verb}() takes no argument, got {argument_text.strip()!r}"
        return verb, "", ""
    if verb not in _EXPECTED_KIND:
        return "", "", (
            f"unknown action {verb!r}; allowed: navigate(object_id), explore(room_id), "
            "find_new_rooms(), done()"
        )
    kind_letter, kind_name = _EXPECTED_KIND[verb]
    argument = _ARGUMENT.fullmatch(argument_text)
    if argument is None or bool(argument.group("open")) != bool(argument.group("close")):
        return "", "", f"{verb} needs one {kind_name} id, got {argument_text.strip()!r}"
    kind = (argument.group("kind") or kind_letter).upper()
    if kind != kind_letter:
        return "", "", f"{verb} needs a {kind_letter} ({kind_name}) id, got a {kind} id"
    identifier = int(argument.group("id"))
    valid_ids = valid_object_ids if verb == "navigate" else valid_room_ids
    if identifier not in valid_ids:
        return "", "", (
            f"{kind_name} id {identifier} is not in the prompt; valid {kind_name} ids: "
            f"{_format_ids(valid_ids)}"
        )
    return verb, str(identifier), ""


def parse_answer(
    text: str, valid_object_ids: Collection[int], valid_room_ids: Collection[int]
) -> ParsedAnswer:
    """Parse a model answer into an allowed action; never raises.

    Args:
        text: The answer as generated.
        valid_object_ids: Object ids navigate may name.
        valid_room_ids: Room ids explore may name.

    Returns:
        The parsed answer; `valid` is False with a reason for anything else.
    """
    if not isinstance(text, str):
        return _invalid(f"answer is a {type(text).__name__}, not text", "", "")
    history = _section(text, "HISTORY") or ""
    reasoning = _section(text, "REASONING") or ""
    content = _section(text, "ACTION")
    if content is None:
        return _invalid("no <ACTION> tag in the answer", history, reasoning)
    action, argument, reason = _parse_action(content, valid_object_ids, valid_room_ids)
    if reason:
        return _invalid(reason, history, reasoning)
    return ParsedAnswer(action, argument, True, "", history, reasoning)


def parse_check(text: str) -> ParsedAnswer:
    """A target check's answer: valid with action "yes" or "no" when exactly one of the two words
    appears in it ("yes", "No.", "<ANSWER>yes</ANSWER>", "It is not; no"); never raises."""
    if not isinstance(text, str):
        return _invalid(f"answer is a {type(text).__name__}, not text", "", "")
    said = {word for word in re.findall(r"[a-z]+", text.lower()) if word in CHECK_ANSWERS}
    if len(said) != 1:
        return _invalid(f"a target check is answered yes or no, got {text[:80]!r}", "", "")
    return ParsedAnswer(said.pop(), "", True, "")
