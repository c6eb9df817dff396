"""The per-prompt answer grammar allows exactly the actions the prompt permits."""

import re

import pytest

from localnav_ros.decider import DeciderError, ResponseFormat, build_grammar, check_gbnf


def test_the_grammar_names_only_the_valid_ids():
    grammar = build_grammar([12, 6, 6], [1], ResponseFormat())
    assert 'object-id ::= "6" | "12"' in grammar.text
    assert 'room-id ::= "1"' in grammar.text
    check_gbnf(grammar.text)


def test_without_objects_or_rooms_only_find_new_rooms_and_done_remain():
    text = build_grammar([], [], ResponseFormat()).text
    assert "navigate" not in text and "explore" not in text
    assert re.search(r'action ::= "find_new_rooms\(\)" \| "done\(\)"', text)


def test_max_tokens_covers_the_longest_answer():
    response = ResponseFormat(history_max_chars=10, reasoning_max_chars=20)
    grammar = build_grammar([123456], [7], response)
    longest = (
        "<HISTORY>" + "h" * 10 + "</HISTORY>\n<REASONING>" + "r" * 20
        + "</REASONING>\n<ACTION>find_new_rooms()</ACTION>"
    )
    assert grammar.max_tokens == len(longest) + 1


def test_the_reasoning_bound_moves_max_tokens_one_for_one():
    short = build_grammar([1], [1], ResponseFormat(reasoning_max_chars=100)).max_tokens
    long = build_grammar([1], [1], ResponseFormat(reasoning_max_chars=300)).max_tokens
    assert long - short == 200


def test_the_no_cot_variant_has_only_the_action_tag():
    grammar = build_grammar([3], [], ResponseFormat(chain_of_thought=False))
    assert grammar.text.startswith('root ::= "<ACTION>" action "</ACTION>"')
    assert "REASONING" not in grammar.text
    assert grammar.max_tokens == len("<ACTION>find_new_rooms()</ACTION>") + 1


def test_zero_length_bounds_still_give_a_valid_grammar():
    grammar = build_grammar([1], [2], ResponseFormat(history_max_chars=0, reasoning_max_chars=0))
    check_gbnf(grammar.text)
    assert 'history ::= ""' in grammar.text


def test_a_negative_id_is_refused():
    with pytest.raises(DeciderError, match="id -3 is negative"):
        build_grammar([-3], [], ResponseFormat())


def test_an_absurd_reasoning_bound_is_refused():
    with pytest.raises(DeciderError, match="reasoning_max_chars=5000"):
        ResponseFormat(reasoning_max_chars=5000)


def test_a_target_check_is_answered_under_the_yes_no_grammar():
    from localnav_ros.decider.grammar import build_check_grammar, grammar_for
    from localnav_ros.decider.types import DecisionInput

    check = grammar_for(DecisionInput("q", valid_object_ids=frozenset({3}), check=True), ResponseFormat())
    assert check == build_check_grammar() and check.text == 'root ::= "yes" | "no"\n' and check.max_tokens == 4
    decision = grammar_for(DecisionInput("q", valid_object_ids=frozenset({3})), ResponseFormat())
    assert "navigate" in decision.text
