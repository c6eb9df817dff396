"""Properties of the per-prompt answer grammar, checked against llama.cpp's own grammar engine.

For random id sets and bounds: the grammar passes our checker and llama.cpp parses it; answers
drawn from the grammar (a random derivation of its rules) are accepted token by token by
llama.cpp's grammar sampler, fit max_tokens, and parse back into the allowed action they spell;
an answer naming an id outside the prompt is refused by both the grammar and the parser.
The vocabulary is the embedded SmolLM2's (loaded vocab-only, no weights).
"""

from __future__ import annotations

import ctypes
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from localnav_ros.decider import ResponseFormat, build_grammar, check_gbnf, parse_answer
from localnav_ros.decider.gbnf import _Alt, _Class, _Lit, _Ref, _Rep, _Seq

llama_cpp = pytest.importorskip("llama_cpp", reason="llama-cpp-python is not installed")

IDS = st.frozensets(st.integers(0, 2**32 - 1), max_size=12)  # Prompt ids are uint32
FORMATS = st.builds(ResponseFormat, chain_of_thought=st.booleans(),
                    history_max_chars=st.integers(0, 40), reasoning_max_chars=st.integers(0, 60))
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def vocab():
    """The embedded model's tokenizer, vocabulary only."""
    from localnav_ros.decider.llama_loading import default_model_path

    llm = llama_cpp.Llama(model_path=str(default_model_path()), vocab_only=True, verbose=False)
    yield llm
    llm.close()


class GrammarSampler:
    """llama.cpp's grammar sampler over a vocabulary: which token sequences the grammar allows."""

    def __init__(self, llm, text: str) -> None:  # noqa: ANN001 - llama_cpp.Llama
        self.llm = llm
        self.vocab = llama_cpp.llama_model_get_vocab(llm.model)
        self.sampler = llama_cpp.llama_sampler_init_grammar(self.vocab, text.encode(), b"root")

    def parsed(self) -> bool:
        return bool(self.sampler)  # NULL when llama.cpp's grammar parser refuses the text

    def _allows(self, token: int) -> bool:
        candidate = (llama_cpp.llama_token_data * 1)()
        candidate[0].id, candidate[0].logit, candidate[0].p = token, 0.0, 0.0
        array = llama_cpp.llama_token_data_array(data=candidate, size=1, selected=-1, sorted=False)
        llama_cpp.llama_sampler_apply(self.sampler, ctypes.byref(array))
        return candidate[0].logit != float("-inf")

    def accepts(self, answer: str) -> bool:
        """Every token of answer is allowed in turn, and then the end of text."""
        tokens = self.llm.tokenize(answer.encode(), add_bos=False, special=False)
        assert self.llm.detokenize(tokens).decode() == answer
        for token in tokens:
            if not self._allows(token):
                return False
            llama_cpp.llama_sampler_accept(self.sampler, token)
        return self._allows(llama_cpp.llama_vocab_eos(self.vocab))

    def close(self) -> None:
        if self.sampler:
            llama_cpp.llama_sampler_free(self.sampler)


def derive(draw, node, rules) -> str:  # noqa: ANN001 - hypothesis draw, a parsed GBNF node
    """A random string the grammar node produces (the grammar is bounded, so this ends)."""
    if isinstance(node, _Lit):
        return node.text
    if isinstance(node, _Class):
        low, high = draw(st.sampled_from(node.ranges))
        return chr(draw(st.integers(low, high)))
    if isinstance(node, _Ref):
        return derive(draw, rules[node.name], rules)
    if isinstance(node, _Seq):
        return "".join(derive(draw, item, rules) for item in node.items)
    if isinstance(node, _Alt):
        return derive(draw, draw(st.sampled_from(node.options)), rules)
    assert isinstance(node, _Rep) and node.max_count is not None
    return "".join(derive(draw, node.item, rules) for _ in range(draw(st.integers(node.min_count, node.max_count))))


@SETTINGS
@given(objects=IDS, rooms=IDS, response=FORMATS)
def test_every_grammar_built_from_valid_ids_is_parsed_by_llama_cpp(vocab, objects, rooms, response):
    grammar = build_grammar(objects, rooms, response)
    check_gbnf(grammar.text)
    sampler = GrammarSampler(vocab, grammar.text)
    try:
        assert sampler.parsed(), grammar.text
    finally:
        sampler.close()


@SETTINGS
@given(objects=IDS, rooms=IDS, response=FORMATS, data=st.data())
def test_answers_the_grammar_allows_are_accepted_by_llama_cpp_fit_max_tokens_and_parse_back(
    vocab, objects, rooms, response, data
):
    grammar = build_grammar(objects, rooms, response)
    answer = derive(data.draw, _Ref("root"), check_gbnf(grammar.text).rules)
    sampler = GrammarSampler(vocab, grammar.text)
    try:
        assert sampler.accepts(answer), answer
    finally:
        sampler.close()
    assert len(answer.encode()) < grammar.max_tokens
    parsed = parse_answer(answer, objects, rooms)
    assert parsed.valid, (answer, parsed.invalid_reason)
    spelled = re.search(r"<ACTION>(.*)</ACTION>", answer).group(1)
    assert spelled == f"{parsed.action}({parsed.argument})"
    if parsed.action == "navigate":
        assert int(parsed.argument) in objects
    if parsed.action == "explore":
        assert int(parsed.argument) in rooms


@SETTINGS
@given(objects=IDS.filter(bool), rooms=IDS, response=FORMATS, data=st.data())
def test_an_id_outside_the_prompt_is_refused_by_the_grammar_and_by_the_parser(vocab, objects, rooms, response, data):
    hallucinated = data.draw(st.integers(0, 2**32 - 1).filter(lambda i: i not in objects))
    grammar = build_grammar(objects, rooms, response)
    allowed = derive(data.draw, _Ref("root"), check_gbnf(grammar.text).rules)
    answer = re.sub(r"<ACTION>.*</ACTION>", f"<ACTION>navigate({hallucinated})</ACTION>", allowed)
    sampler = GrammarSampler(vocab, grammar.text)
    try:
        assert not sampler.accepts(answer)
    finally:
        sampler.close()
    parsed = parse_answer(answer, objects, rooms)
    assert not parsed.valid and f"object id {hallucinated} is not in the prompt" in parsed.invalid_reason
