"""The answer parser reads every format the paper shows, never raises, and says why not."""

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from localnav_ros.decider import parse_answer
from localnav_ros.decider.parser import parse_check
from localnav_ros.vocab import ACTIONS

OBJECTS = {6, 12}
ROOMS = {1, 2}


@pytest.mark.parametrize(
    ("answer", "action", "argument"),
    [
        ("<ACTION>navigate(6)</ACTION>", "navigate", "6"),
        ("<ACTION>navigate(appliances_O(6))</ACTION>", "navigate", "6"),
        ("<ACTION>navigate(O(12))</ACTION>", "navigate", "12"),
        ("<ACTION>navigate(O12)</ACTION>", "navigate", "12"),
        ("<ACTION>navigate(living room_kitchen_O( 6 ))</ACTION>", "navigate", "6"),
        ("<ACTION>explore(R(1))</ACTION>", "explore", "1"),
        ("<ACTION>explore(2)</ACTION>", "explore", "2"),
        ("<ACTION>find_new_rooms()</ACTION>", "find_new_rooms", ""),
        ("<ACTION>done()</ACTION>", "done", ""),
        ("<action> Done( ) </action>", "done", ""),
        ("<ACTION>navigate(6).</ACTION>", "navigate", "6"),
    ],
)
def test_every_paper_format_parses(answer, action, argument):
    parsed = parse_answer(answer, OBJECTS, ROOMS)
    assert (parsed.valid, parsed.action, parsed.argument, parsed.invalid_reason) == (
        True, action, argument, ""
    )


def test_junk_around_the_tags_and_missing_closing_tags_are_tolerated():
    answer = (
        "Sure! Here it is:\n<HISTORY>went to the kitchen<REASONING>the fridge is O6\n"
        "<ACTION>navigate(appliances_O(6))\n\nHope that helps"
    )
    parsed = parse_answer(answer, OBJECTS, ROOMS)
    assert parsed.valid and parsed.argument == "6"
    assert parsed.history == "went to the kitchen"
    assert parsed.reasoning == "the fridge is O6"


def test_the_last_action_tag_counts():
    answer = "<REASONING>not <ACTION>done()</ACTION> yet</REASONING><ACTION>explore(1)</ACTION>"
    assert parse_answer(answer, OBJECTS, ROOMS).action == "explore"


@pytest.mark.parametrize(
    ("answer", "reason"),
    [
        ("navigate(6)", "no <ACTION> tag"),
        ("<ACTION>navigate(7)</ACTION>", r"object id 7 is not in the prompt; valid object ids: \[6, 12\]"),
        ("<ACTION>explore(R(9))</ACTION>", r"room id 9 is not in the prompt"),
        ("<ACTION>navigate(R(1))</ACTION>", "navigate needs a O \\(object\\) id, got a R id"),
        ("<ACTION>explore(O(6))</ACTION>", "explore needs a R \\(room\\) id, got a O id"),
        ("<ACTION>find_new_rooms(3)</ACTION>", "takes no argument"),
        ("<ACTION>fly(3)</ACTION>", "unknown action 'fly'"),
        ("<ACTION>navigate(the fridge)</ACTION>", "navigate needs one object id"),
        ("<ACTION>navigate(O(6)</ACTION>", "unbalanced parentheses"),
        ("<ACTION>go to the fridge</ACTION>", "is not a call"),
        ("<ACTION>" + "x" * 500 + "</ACTION>", "is not a call"),
    ],
)
def test_an_invalid_answer_says_why(answer, reason):
    parsed = parse_answer(answer, OBJECTS, ROOMS)
    assert not parsed.valid and parsed.action == "" and parsed.argument == ""
    assert re.search(reason, parsed.invalid_reason), parsed.invalid_reason


def test_a_non_text_answer_is_invalid_not_an_exception():
    assert parse_answer(None, OBJECTS, ROOMS).invalid_reason == "answer is a NoneType, not text"


_PIECES = st.sampled_from(
    ["<ACTION>", "</ACTION>", "<HISTORY>", "<REASONING>", "navigate(", "explore(", "O(", "R(",
     "_", ")", "(", "6", "99999999999", "done()", "find_new_rooms()", " ", "\n", "<", ">", "/"]
)


@settings(max_examples=400, deadline=None)
@given(st.lists(st.one_of(_PIECES, st.text(max_size=8)), max_size=30).map("".join))
def test_fuzzed_answers_never_raise_and_stay_consistent(answer):
    parsed = parse_answer(answer, OBJECTS, ROOMS)
    if parsed.valid:
        assert parsed.action in ACTIONS and parsed.invalid_reason == ""
        if parsed.action == "navigate":
            assert int(parsed.argument) in OBJECTS
        if parsed.action == "explore":
            assert int(parsed.argument) in ROOMS
    else:
        assert parsed.action == "" and parsed.invalid_reason


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=2000))
def test_arbitrary_unicode_never_raises(answer):
    parse_answer(answer, OBJECTS, ROOMS)


@pytest.mark.parametrize("answer, action", [("yes", "yes"), ("No.", "no"), ("<ANSWER>yes</ANSWER>", "yes"),
                                            (" It is not; no", "no"), ("YES, it is the sofa", "yes")])
def test_a_target_check_answer_is_yes_or_no(answer, action):
    parsed = parse_check(answer)
    assert (parsed.valid, parsed.action, parsed.argument) == (True, action, "")


@pytest.mark.parametrize("answer", ["", "maybe", "yes or no", "yesterday", "done()", None])
def test_a_check_answer_without_exactly_one_yes_or_no_is_invalid(answer):
    parsed = parse_check(answer)
    assert not parsed.valid and parsed.action == "" and parsed.invalid_reason
