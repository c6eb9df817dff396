"""What a decider takes, what it returns, and the interface every backend implements.

Backends differ in where the answer comes from (llama.cpp in process, an HTTP endpoint, a
recording, a scripted teacher); the navigator and the node only ever see these types.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from localnav_ros.decider.parser import parse_answer, parse_check

__all__ = [
    "Backend",
    "DecisionInput",
    "DecisionResult",
    "result_from_text",
    "seed_for_request",
]

@dataclass(frozen=True)
class DecisionInput:
    """One request for a high-level action.

    Attributes:
        text: The full prompt text from the composer (instructions, scene graph, history).
        valid_object_ids: Object ids `navigate` may name.
        valid_room_ids: Room ids `explore` may name.
        request_id: The navigator's id for this request; replay keys on it.
        seed: Sampling seed for this request (same input and seed give the same answer).
        image_rgb: The set-of-marks frame, HxWx3 uint8 RGB, or None.
        panorama_rgb: The look-around panorama, HxWx3 uint8 RGB, or None.
        check: A target check's question (answered yes or no), not a decision.
    """

    text: str
    valid_object_ids: frozenset[int] = field(default_factory=frozenset)
    valid_room_ids: frozenset[int] = field(default_factory=frozenset)
    request_id: str = ""
    seed: int = 0
    image_rgb: np.ndarray | None = None
    panorama_rgb: np.ndarray | None = None
    check: bool = False

    def images_rgb(self) -> list[np.ndarray]:
        """The images present, set-of-marks frame first."""
        return [image for image in (self.image_rgb, self.panorama_rgb) if image is not None]


@dataclass(frozen=True)
class DecisionResult:
    """A backend's answer, parsed, with its cost.

    Attributes:
        raw_text: The model's answer exactly as generated.
        action: One of ACTIONS (CHECK_ANSWERS for a check), or "" when the answer is invalid.
        argument: The object id (navigate) or room id (explore) as text, "" otherwise.
        valid: Whether the answer parsed into an allowed action.
        invalid_reason: Why it did not, "" when valid.
        prompt_tokens: Tokens in the prompt, cached ones included.
        generated_tokens: Tokens generated.
        prompt_seconds: Time spent evaluating the (uncached part of the) prompt, in seconds.
        generation_seconds: Time spent generating, in seconds.
        backend: Name of the backend that answered.
        cached_prompt_tokens: Prompt tokens reused from the KV cache (llama_cpp only).
    """

    raw_text: str
    action: str
    argument: str
    valid: bool
    invalid_reason: str
    prompt_tokens: int
    generated_tokens: int
    prompt_seconds: float
    generation_seconds: float
    backend: str
    cached_prompt_tokens: int = 0


@runtime_checkable
class Backend(Protocol):
    """Anything that turns a DecisionInput into a DecisionResult."""

    def decide(self, inp: DecisionInput) -> DecisionResult:
        """Answer one request; raises DeciderError when no answer can be produced."""
        ...


def seed_for_request(base_seed: int, request_id: str) -> int:
    """A per-request sampling seed derived from a run seed and the request id.

    Deterministic across processes (crc32, not Python's salted hash), so a replayed run
    samples the same answers; always in [1, 2**31) because llama.cpp treats some values
    (0xFFFFFFFF) as "random".
    """
    mixed = zlib.crc32(request_id.encode("utf-8"), base_seed & 0xFFFFFFFF)
    return mixed % (2**31 - 1) + 1


def result_from_text(
    raw_text: str,
    inp: DecisionInput,
    backend: str,
    *,
    prompt_tokens: int = 0,
    generated_tokens: int = 0,
    prompt_seconds: float = 0.0,
    generation_seconds: float = 0.0,
    cached_prompt_tokens: int = 0,
) -> DecisionResult:
    """Parse an answer against the input's valid ids and package it with its cost.

    Every backend ends here, so an answer means the same whichever backend produced it.
    """
    parsed = parse_check(raw_text) if inp.check else parse_answer(raw_text, inp.valid_object_ids, inp.valid_room_ids)
    return DecisionResult(
        raw_text=raw_text,
        action=parsed.action,
        argument=parsed.argument,
        valid=parsed.valid,
        invalid_reason=parsed.invalid_reason,
        prompt_tokens=prompt_tokens,
        generated_tokens=generated_tokens,
        prompt_seconds=prompt_seconds,
        generation_seconds=generation_seconds,
        backend=backend,
        cached_prompt_tokens=cached_prompt_tokens,
    )
