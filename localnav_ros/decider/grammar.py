"""The per-prompt GBNF grammar of the paper's answer format, built from the valid ids.

With the grammar on, the model can only write
`<HISTORY>...</HISTORY>\\n<REASONING>...</REASONING>\\n<ACTION>one allowed action</ACTION>`,
so every answer parses into an action whose id is in the prompt. The free-text parts are
printable ASCII without '<' (so a closing tag cannot be faked) and bounded in characters,
which bounds the whole answer: `max_tokens` is that bound plus the end-of-text token, and
output is never cut mid-structure. Actions are written in the plain form `navigate(6)` /
`explore(1)`, one of the forms the paper shows. A target check's grammar allows `yes` or `no` only.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.gbnf import check_gbnf, worst_case_bytes
from localnav_ros.vocab import ARGUMENT_FREE_ACTIONS, CHECK_ANSWERS

if TYPE_CHECKING:
    from localnav_ros.decider.types import DecisionInput

__all__ = ["ResponseFormat", "ResponseGrammar", "build_check_grammar", "build_grammar", "grammar_for"]

#: Printable ASCII except '<' (0x3C): space..';' and '='..'~'.
_TEXT_CHAR = "[ -;=-~]"


@dataclass(frozen=True)
class ResponseFormat:
    """How the answer is shaped and bounded.

    Attributes:
        use_grammar: Constrain generation with the grammar (backends that support it).
        chain_of_thought: Ask for HISTORY and REASONING before ACTION; False gives the
            no-CoT variant `<ACTION>...</ACTION>` only.
        history_max_chars: Upper bound on the HISTORY text, in characters.
        reasoning_max_chars: Upper bound on the REASONING text, in characters.
    """

    use_grammar: bool = True
    chain_of_thought: bool = True
    history_max_chars: int = 160
    reasoning_max_chars: int = 320

    def __post_init__(self) -> None:
        for name in ("history_max_chars", "reasoning_max_chars"):
            value = getattr(self, name)
            if not 0 <= value <= 4000:
                raise DeciderError(f"{name}={value} is out of range; use 0..4000 characters")


@dataclass(frozen=True)
class ResponseGrammar:
    """A checked grammar and the token budget that covers its longest answer.

    Attributes:
        text: GBNF source, already checked by `check_gbnf`.
        max_tokens: Generation budget: worst-case answer bytes plus one end-of-text token.
    """

    text: str
    max_tokens: int


def _id_rule(name: str, ids: Iterable[int]) -> str:
    literals = " | ".join(f'"{int(i)}"' for i in sorted(set(ids)))
    return f"{name} ::= {literals}"


def _text_rule(name: str, max_chars: int) -> str:
    body = f"{_TEXT_CHAR}{{0,{max_chars}}}" if max_chars > 0 else '""'
    return f"{name} ::= {body}"


def build_grammar(
    valid_object_ids: Iterable[int], valid_room_ids: Iterable[int], response: ResponseFormat
) -> ResponseGrammar:
    """The grammar allowing exactly the actions this prompt permits.

    navigate is offered only when some object id is valid, explore only when some room id
    is; find_new_rooms() and done() are always allowed.

    Args:
        valid_object_ids: Ids navigate may name.
        valid_room_ids: Ids explore may name.
        response: Bounds and the CoT switch.

    Returns:
        The checked grammar and its max_tokens.

    Raises:
        DeciderError: if an id is negative (the grammar would not be what was asked).
    """
    object_ids = sorted({int(i) for i in valid_object_ids})
    room_ids = sorted({int(i) for i in valid_room_ids})
    for value in (*object_ids, *room_ids):
        if value < 0:
            raise DeciderError(f"id {value} is negative; scene-graph ids are unsigned")
    actions = []
    rules = []
    if object_ids:
        actions.append("navigate")
        rules.append('navigate ::= "navigate(" object-id ")"')
        rules.append(_id_rule("object-id", object_ids))
    if room_ids:
        actions.append("explore")
        rules.append('explore ::= "explore(" room-id ")"')
        rules.append(_id_rule("room-id", room_ids))
    actions += [f'"{action}()"' for action in ARGUMENT_FREE_ACTIONS]
    rules.insert(0, "action ::= " + " | ".join(actions))
    if response.chain_of_thought:
        root = (
            'root ::= "<HISTORY>" history "</HISTORY>\\n<REASONING>" reasoning '
            '"</REASONING>\\n<ACTION>" action "</ACTION>"'
        )
        rules.append(_text_rule("history", response.history_max_chars))
        rules.append(_text_rule("reasoning", response.reasoning_max_chars))
    else:
        root = 'root ::= "<ACTION>" action "</ACTION>"'
    text = "\n".join([root, *rules]) + "\n"
    checked = check_gbnf(text)
    return ResponseGrammar(text=text, max_tokens=worst_case_bytes(checked) + 1)


def build_check_grammar() -> ResponseGrammar:
    """The grammar of a target check's answer: yes or no."""
    text = "root ::= " + " | ".join(f'"{answer}"' for answer in CHECK_ANSWERS) + "\n"
    return ResponseGrammar(text=text, max_tokens=worst_case_bytes(check_gbnf(text)) + 1)


def grammar_for(inp: DecisionInput, response: ResponseFormat) -> ResponseGrammar:
    """The grammar an input is answered under: the check's, or the decision's from its valid ids."""
    if inp.check:
        return build_check_grammar()
    return build_grammar(inp.valid_object_ids, inp.valid_room_ids, response)
