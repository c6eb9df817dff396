"""The shared words: the enums that mirror .msg constants equal the contract in msg_schemas/."""

import re

import pytest

from localnav_ros.decider.grammar import ResponseFormat, build_grammar
from localnav_ros.paths import SCHEMA_ROOT
from localnav_ros.vocab import ACTIONS, ARGUMENT_FREE_ACTIONS, NavState, OperatorCommand, PlannerState


def msg_constants(name: str) -> dict[str, int]:
    """NAME=value constants of a localnav_msgs .msg file, read from the file itself."""
    text = (SCHEMA_ROOT / "localnav_msgs" / "msg" / f"{name}.msg").read_text()
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^\s*u?int\d+\s+([A-Z_]+)\s*=\s*(\d+)", text, re.M)}


@pytest.mark.parametrize(("enum", "msg"), [(NavState, "NavStatus"), (OperatorCommand, "PoseCommand"),
                                           (PlannerState, "PlannerStatus")])
def test_an_enum_holds_exactly_the_constants_of_its_message(enum, msg):
    assert {member.name: member.value for member in enum} == msg_constants(msg)


def test_every_action_is_one_the_grammar_can_produce():
    grammar = build_grammar([3], [1], ResponseFormat()).text
    assert all(f"{action}(" in grammar for action in ACTIONS)
    assert set(ARGUMENT_FREE_ACTIONS) <= set(ACTIONS)
