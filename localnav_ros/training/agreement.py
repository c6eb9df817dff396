"""Offline decision agreement: a decider's actions against the teacher's on held-out trace records.

Why: a closed-loop ObjectNav episode with a llama.cpp student costs 4-10 minutes of CPU here, so
the ablation's success rate moves in steps of one episode in twelve and cannot tell two
checkpoints apart. The scripted teacher decides from the prompt text alone
(decider/teacher.py), so on any recorded prompt its action is the label a student can learn and
be scored against, at the cost of one prompt. Agreement is a proxy for choosing between
checkpoints and quantizations, not a replacement for the closed-loop success rate: it scores
the states the teacher visited, not the ones the student would reach.

The student answers each record exactly as the decider node would: the record's prompt, valid
ids and images as a DecisionInput, sampled with the node's per-request seed.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from localnav_ros.decider.parser import parse_answer, parse_check
from localnav_ros.decider.types import Backend, DecisionInput, seed_for_request
from localnav_ros.training.errors import TrainingError
from localnav_ros.vocab import ACTIONS, ARGUMENT_FREE_ACTIONS, CHECK_ANSWERS

__all__ = ["ActionAgreement", "AgreementReport", "agreement_table", "decision_agreement", "record_input"]

logger = logging.getLogger(__name__)

PROGRESS_EVERY = 10
"""Records between progress lines: a llama.cpp student takes seconds a record on a CPU."""


@dataclass(frozen=True)
class ActionAgreement:
    """How the student answered the records where the teacher chose one action.

    Attributes:
        records: Records whose teacher action is this one.
        same_action: The student chose the same action (any argument).
        exact: Same action and the same object or room id.
    """

    records: int
    same_action: int
    exact: int


@dataclass(frozen=True)
class AgreementReport:
    """A decider scored against the teacher's actions.

    Attributes:
        records: Records scored.
        homes: Distinct homes they come from.
        valid: Answers that parsed into an allowed action.
        exact: Answers with the teacher's action and argument.
        by_teacher_action: Teacher action -> how the student answered those records.
        answered: Student action -> count ("invalid" for answers that did not parse).
        generated_tokens: Mean generated tokens per answer.
        seconds_per_decision: Mean wall time of one answer.
        checks: Target-check records, teacher answer (yes, no) -> student answer (yes, no,
            invalid) -> count; scored apart, since a yes or no is not an action.
    """

    records: int
    homes: int
    valid: int
    exact: int
    by_teacher_action: dict[str, ActionAgreement]
    answered: dict[str, int]
    generated_tokens: float
    seconds_per_decision: float
    checks: dict[str, dict[str, int]] = field(default_factory=dict)

    @property
    def exact_rate(self) -> float:
        """Share of records answered with the teacher's action and argument (0 without decisions)."""
        return self.exact / self.records if self.records else 0.0

    def constant_baseline(self) -> tuple[str, int]:
        """The argument-free action that, answered every time, would score most, and its score.

        A student that scores no more than this has learned the action mix, not the prompt.
        """
        return max(((a, self.by_teacher_action[a].records if a in self.by_teacher_action else 0)
                    for a in ARGUMENT_FREE_ACTIONS), key=lambda item: item[1])


def _read_rgb(path: str) -> np.ndarray | None:
    if not path:
        return None
    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        raise TrainingError(f"trace image {path} is missing or not an image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def record_input(row: Mapping[str, Any], base_seed: int) -> DecisionInput:
    """The DecisionInput the decider node built for this record (image paths absolute, as load_traces gives).

    The record keeps the request id, and with it the sampling seed is the node's; traces made
    before it was kept had no target checks, so there the decision's 0-based step gives it (the
    navigator numbers a task's requests "<task_id>-<n>" from 1).
    """
    request_id = row.get("request_id") or f"{row['episode_id']}-{row['step'] + 1}"
    return DecisionInput(
        text=row["prompt_text"],
        valid_object_ids=frozenset(int(i) for i in row["valid_object_ids"]),
        valid_room_ids=frozenset(int(i) for i in row["valid_room_ids"]),
        request_id=request_id,
        seed=seed_for_request(base_seed, request_id),
        image_rgb=_read_rgb(row["image_path"]),
        panorama_rgb=_read_rgb(row["panorama_path"]),
        check=bool(row.get("check", False)),
    )


def decision_agreement(rows: Iterable[Mapping[str, Any]], backend: Backend, base_seed: int = 0) -> AgreementReport:
    """Answer every record with backend and compare with the teacher's answer in response_text: the
    decisions' actions, and apart from them the target checks' yes or no.

    Raises:
        TrainingError: for no records, or a record whose teacher answer does not parse (such a
            record cannot be scored; traces never hold one).
    """
    teacher: Counter[str] = Counter()
    same: Counter[str] = Counter()
    exact: Counter[str] = Counter()
    answered: Counter[str] = Counter()
    checks: dict[str, Counter[str]] = {answer: Counter() for answer in CHECK_ANSWERS}
    homes: set[str] = set()
    tokens = 0
    seconds = 0.0
    for row in rows:
        inp = record_input(row, base_seed)
        if inp.check:
            label = parse_check(row["response_text"])
            if not label.valid:
                raise TrainingError(f"record {inp.request_id}: the teacher's check answer is not yes or no")
            said = backend.decide(inp)
            checks[label.action][said.action if said.valid else "invalid"] += 1
            continue
        label = parse_answer(row["response_text"], inp.valid_object_ids, inp.valid_room_ids)
        if not label.valid:
            raise TrainingError(
                f"record {inp.request_id}: the teacher answer does not parse ({label.invalid_reason}); "
                "agreement needs the traces' own answers"
            )
        started = time.perf_counter()
        result = backend.decide(inp)
        seconds += time.perf_counter() - started
        tokens += result.generated_tokens
        homes.add(row["home_id"])
        teacher[label.action] += 1
        answered[result.action if result.valid else "invalid"] += 1
        if result.valid and result.action == label.action:
            same[label.action] += 1
            exact[label.action] += result.argument == label.argument
        scored = sum(teacher.values())
        if scored % PROGRESS_EVERY == 0:
            logger.info("%d records scored, %d exact, %.1f s a decision", scored, sum(exact.values()), seconds / scored)
    records = sum(teacher.values())
    if not records and not any(checks.values()):
        raise TrainingError("no records to score; pass a trace folder that holds decisions or target checks")
    return AgreementReport(
        records=records,
        homes=len(homes),
        valid=records - answered["invalid"],
        exact=sum(exact.values()),
        by_teacher_action={a: ActionAgreement(teacher[a], same[a], exact[a]) for a in ACTIONS if teacher[a]},
        answered={a: answered[a] for a in (*ACTIONS, "invalid") if answered[a]},
        generated_tokens=tokens / records if records else 0.0,
        seconds_per_decision=seconds / records if records else 0.0,
        checks={teacher_said: dict(counts) for teacher_said, counts in checks.items() if counts},
    )


def agreement_table(report: AgreementReport) -> str:
    """Markdown: one row per teacher action, then the total, and the student's action mix; then the
    target checks by the teacher's answer."""
    lines = []
    if report.records:
        lines += [
            "| teacher action | records | student same action | student exact |",
            "|---|---:|---:|---:|",
        ]
        for action, row in report.by_teacher_action.items():
            lines.append(f"| {action} | {row.records} | {row.same_action} | {row.exact} |")
        same_total = sum(row.same_action for row in report.by_teacher_action.values())
        lines.append(f"| **all** | {report.records} | {same_total} | {report.exact} ({100 * report.exact_rate:.1f}%) |")
        mix = ", ".join(f"{action} {count}" for action, count in report.answered.items())
        constant, constant_exact = report.constant_baseline()
        lines += [
            "",
            f"{report.records} records from {report.homes} homes; valid answers {report.valid}; "
            f"student answered: {mix}.",
            f"Answering {constant}() every time would score {constant_exact} "
            f"({100 * constant_exact / report.records:.1f}%).",
            f"{report.generated_tokens:.1f} generated tokens and {report.seconds_per_decision:.2f} s per decision.",
        ]
    for teacher_said, counts in report.checks.items():
        answers = ", ".join(f"{said} {count}" for said, count in sorted(counts.items()))
        lines.append(f"Target checks the teacher answered {teacher_said}: {sum(counts.values())}; "
                     f"student answered {answers}.")
    return "\n".join(lines) + "\n"
