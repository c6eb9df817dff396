"""Decider configs refuse out-of-range values at start-up, naming the parameter and its range."""

import pytest

from localnav_ros.decider import DeciderError
from localnav_ros.decider.config import LlamaCppConfig, OpenAIConfig, SamplingConfig


@pytest.mark.parametrize(("config", "values", "message"), [
    (SamplingConfig, {"temperature": -0.1}, r"sampling.temperature=-0.1 is out of range: set it at least 0"),
    (SamplingConfig, {"top_p": 1.5}, r"sampling.top_p=1.5 is out of range: set it within \(0, 1\]"),
    (SamplingConfig, {"top_k": -1}, r"sampling.top_k=-1"),
    (SamplingConfig, {"temperature": float("nan")}, r"sampling.temperature=nan"),
    (LlamaCppConfig, {"n_ctx": 0}, r"llama_cpp.n_ctx=0 is out of range: set it at least 1"),
    (LlamaCppConfig, {"n_threads": -2}, r"llama_cpp.n_threads=-2"),
    (OpenAIConfig, {"timeout_s": 0.0}, r"openai.timeout_s=0 is out of range: set it above 0"),
    (OpenAIConfig, {"max_retries": -1}, r"openai.max_retries=-1"),
])
def test_an_out_of_range_value_is_refused_with_the_parameter_and_its_range(config, values, message):
    with pytest.raises(DeciderError, match=message):
        config(**values)


def test_the_paper_defaults_are_in_range():
    SamplingConfig(), LlamaCppConfig(), OpenAIConfig()
