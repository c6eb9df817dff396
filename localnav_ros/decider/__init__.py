"""VLM deciders: turn a set-of-marks prompt into one action of the paper's action space.

One interface (`Backend.decide(DecisionInput) -> DecisionResult`) over several backends
chosen by `DeciderConfig.backend`: llama.cpp in process, an OpenAI-compatible endpoint, a
replayed recording. The grammar, its checker and the answer parser are shared, so an answer
means the same whichever backend wrote it.
"""

from localnav_ros.decider.config import (
    DeciderConfig,
    LlamaCppConfig,
    OpenAIConfig,
    ReplayConfig,
    SamplingConfig,
)
from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.factory import BACKEND_FACTORIES, make_backend
from localnav_ros.decider.gbnf import Grammar, check_gbnf, worst_case_bytes
from localnav_ros.decider.grammar import ResponseFormat, ResponseGrammar, build_grammar
from localnav_ros.decider.parser import ParsedAnswer, parse_answer
from localnav_ros.decider.replay_backend import RecordedAnswer, read_trace, write_trace
from localnav_ros.decider.types import Backend, DecisionInput, DecisionResult, result_from_text, seed_for_request

__all__ = [
    "BACKEND_FACTORIES",
    "Backend",
    "DeciderConfig",
    "DeciderError",
    "DecisionInput",
    "DecisionResult",
    "Grammar",
    "LlamaCppConfig",
    "OpenAIConfig",
    "ParsedAnswer",
    "RecordedAnswer",
    "ReplayConfig",
    "ResponseFormat",
    "ResponseGrammar",
    "SamplingConfig",
    "build_grammar",
    "check_gbnf",
    "make_backend",
    "parse_answer",
    "read_trace",
    "result_from_text",
    "seed_for_request",
    "worst_case_bytes",
    "write_trace",
]
