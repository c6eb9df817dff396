"""Token counters: the estimate against the embedded model's real tokenizer."""

from __future__ import annotations

from pathlib import Path

import pytest

from localnav_ros.prompting import LlamaTokenCounter, PromptError, TextConfig, estimate_tokens, prompt_text, smollm2_gguf_path
from tests.prompting.scenes import large_graph

GOLDEN = Path(__file__).resolve().parents[1] / "resources" / "prompting"


@pytest.fixture(scope="module")
def smollm2() -> LlamaTokenCounter:
    return LlamaTokenCounter(smollm2_gguf_path())


def test_the_embedded_model_ships_a_gguf() -> None:
    path = smollm2_gguf_path()
    assert path.suffix == ".gguf" and path.stat().st_size > 10_000_000


@pytest.mark.parametrize("name", sorted(p.name for p in GOLDEN.glob("*.txt")))
def test_the_estimate_errs_a_little_high_on_real_prompts(smollm2: LlamaTokenCounter, name: str) -> None:
    text = (GOLDEN / name).read_text()
    assert 1.0 <= estimate_tokens(text) / smollm2(text) <= 1.25


def test_a_budget_by_the_real_tokenizer_holds(smollm2: LlamaTokenCounter) -> None:
    cut = prompt_text(large_graph(150), "a bed", config=TextConfig(token_budget=900), counter=smollm2)
    assert cut.omitted_objects > 0
    assert cut.token_count == smollm2(cut.text) <= 900


def test_a_missing_tokenizer_model_is_an_error() -> None:
    with pytest.raises(PromptError, match="tokenizer model /nonexistent.gguf does not exist"):
        LlamaTokenCounter("/nonexistent.gguf")


def test_the_estimate_counts_digits_and_breaks_one_by_one() -> None:
    assert estimate_tokens("R(12)\n") == 6
    assert estimate_tokens("") == 0
