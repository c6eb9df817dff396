"""A decider that answers from a recording, for regression runs.

Answers are keyed by request id and re-parsed against the current prompt's valid ids, so
a replay checks that the graph still asks the same questions; a request that was never
recorded is an error, not a silent fallback.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from localnav_ros.decider.config import ReplayConfig
from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.types import DecisionInput, DecisionResult, result_from_text

__all__ = ["RecordedAnswer", "ReplayBackend", "read_bag_decisions", "read_trace", "write_trace"]

BACKEND_NAME = "replay"


@dataclass(frozen=True)
class RecordedAnswer:
    """One recorded answer and what it cost when it was produced."""

    request_id: str
    raw_text: str
    prompt_tokens: int = 0
    generated_tokens: int = 0
    prompt_seconds: float = 0.0
    generation_seconds: float = 0.0


def write_trace(path: Path, answers: list[RecordedAnswer]) -> None:
    """Write answers as JSONL, one object per line, in the given order."""
    lines = [json.dumps(answer.__dict__, sort_keys=True) for answer in answers]
    path.write_text("".join(line + "\n" for line in lines), encoding="utf-8")


def read_trace(path: Path) -> dict[str, RecordedAnswer]:
    """Read a JSONL trace into answers by request id.

    Raises:
        DeciderError: for a missing file, a bad line, or a request id recorded twice.
    """
    if not path.is_file():
        raise DeciderError(f"trace file {path} does not exist; record one or fix trace_path")
    answers: dict[str, RecordedAnswer] = {}
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            answer = RecordedAnswer(
                request_id=str(record["request_id"]),
                raw_text=str(record["raw_text"]),
                prompt_tokens=int(record.get("prompt_tokens", 0)),
                generated_tokens=int(record.get("generated_tokens", 0)),
                prompt_seconds=float(record.get("prompt_seconds", 0.0)),
                generation_seconds=float(record.get("generation_seconds", 0.0)),
            )
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as error:
            raise DeciderError(
                f"{path}:{number} is not a trace record with request_id and raw_text: {error}"
            ) from error
        if answer.request_id in answers:
            raise DeciderError(f"{path}:{number} records request_id {answer.request_id!r} twice")
        answers[answer.request_id] = answer
    return answers


def read_bag_decisions(path: Path, topic: str) -> dict[str, RecordedAnswer]:
    """Answers from the localnav_msgs/Decision messages on `topic` of a rosbag2 bag.

    A request answered more than once (a retried decision) keeps its last answer.
    """
    from localnav_ros.bags import read_bag  # lazy: the bags subpackage pulls in mcap

    answers: dict[str, RecordedAnswer] = {}
    for message in read_bag(path, topics={topic}):
        decision = message.decode()
        answers[decision.request_id] = RecordedAnswer(
            request_id=decision.request_id,
            raw_text=decision.raw_text,
            prompt_tokens=int(decision.prompt_tokens),
            generated_tokens=int(decision.generated_tokens),
            prompt_seconds=float(decision.prompt_seconds),
            generation_seconds=float(decision.generation_seconds),
        )
    if not answers:
        raise DeciderError(f"bag {path} holds no decisions on topic {topic!r}; check the topic")
    return answers


class ReplayBackend:
    """Answers each request with the answer recorded for its request id."""

    def __init__(self, config: ReplayConfig) -> None:
        """Load the recording named by the config (trace file or bag, exactly one).

        Raises:
            DeciderError: when neither or both sources are set, or the source is unreadable.
        """
        if bool(config.trace_path) == bool(config.bag_path):
            raise DeciderError(
                "replay needs exactly one of trace_path and bag_path, got "
                f"trace_path={config.trace_path!r} bag_path={config.bag_path!r}"
            )
        if config.trace_path:
            self._source = config.trace_path
            self._answers = read_trace(Path(config.trace_path))
        else:
            self._source = config.bag_path
            self._answers = read_bag_decisions(Path(config.bag_path), config.topic)

    def decide(self, inp: DecisionInput) -> DecisionResult:
        """The recorded answer for `inp.request_id`, re-parsed against its valid ids.

        Raises:
            DeciderError: when the request id was never recorded.
        """
        answer = self._answers.get(inp.request_id)
        if answer is None:
            known = sorted(self._answers)[:5]
            raise DeciderError(
                f"no recorded answer for request_id {inp.request_id!r} in {self._source} "
                f"({len(self._answers)} recorded, e.g. {known}); re-record the run or replay "
                "the bag it came from"
            )
        return result_from_text(
            answer.raw_text,
            inp,
            BACKEND_NAME,
            prompt_tokens=answer.prompt_tokens,
            generated_tokens=answer.generated_tokens,
            prompt_seconds=answer.prompt_seconds,
            generation_seconds=answer.generation_seconds,
        )
