"""Offline agreement: a decider answers trace records and its actions are scored against the teacher's."""

import json

import pytest

from localnav_ros.cli import main
from localnav_ros.decider.teacher import TeacherBackend
from localnav_ros.training import TraceRecord, TrainingError, load_traces, write_traces
from localnav_ros.training.agreement import agreement_table, decision_agreement, record_input
from tests.decider.test_teacher import prompt as prompt_text

from .conftest import write_png

# (goal, current room, objects within reach, scene-graph lines, history, object ids) -> the teacher navigates,
# ends, explores, or looks for new rooms.
STATES = [
    ("a sofa", "R(0)", "", ["R(0): bed_O(2)", "R(1): sofa_O(5)"], [], [2, 5]),
    ("a sofa", "R(1)", "sofa_O(5)", ["R(1): sofa_O(5)"], ["navigate(O(5)): reached"], [5]),
    ("a bed", "R(0)", "", ["R(0): sofa_O(1)", "R(1) (bedroom): lamp_O(3)"], [], [1, 3]),
    ("a toilet", "R(0)", "", ["R(0): sofa_O(1)"], ["explore(R(0)): reached (looked around)"], [1]),
]


@pytest.fixture
def held_out(tmp_path):
    """A trace folder of the four states, each answered by the teacher as `train traces` would record it."""
    folder = tmp_path / "traces"
    records = []
    for step, (goal, location, nearby, rooms, history, objects) in enumerate(STATES):
        image = f"images/s{step}.png"
        write_png(folder / image, 40 * step)
        record = TraceRecord(
            episode_id=f"val-1-{step}", home_id=f"home{step % 2}", split="val", step=step, goal=goal,
            prompt_text=prompt_text(goal, location, nearby, rooms, history), response_text="",
            image_path=image, valid_object_ids=objects, valid_room_ids=[0, 1], outcome="success",
        )
        answer = TeacherBackend().decide(record_input({**record.__dict__, "image_path": "", "panorama_path": ""}, 0))
        records.append(TraceRecord(**{**record.__dict__, "response_text": answer.raw_text}))
    write_traces(records, folder)
    return folder


def test_the_teacher_agrees_with_its_own_answers_and_the_states_cover_every_action(held_out):
    report = decision_agreement(load_traces(held_out), TeacherBackend())
    assert set(report.by_teacher_action) == {"navigate", "done", "explore", "find_new_rooms"}
    assert (report.records, report.homes, report.valid, report.exact) == (4, 2, 4, 4)
    assert report.answered == {"navigate": 1, "explore": 1, "find_new_rooms": 1, "done": 1}


def test_a_different_label_costs_exactly_its_record_and_shows_under_its_action(held_out):
    rows = [dict(row) for row in load_traces(held_out)]
    rows[0]["response_text"] = "<ACTION>navigate(2)</ACTION>"  # the bed, not the sofa the teacher picks
    rows[3]["response_text"] = "<ACTION>done()</ACTION>"
    report = decision_agreement(rows, TeacherBackend())
    assert report.exact == 2
    assert report.by_teacher_action["navigate"].same_action == 1 and report.by_teacher_action["navigate"].exact == 0
    assert report.by_teacher_action["done"].records == 2 and report.by_teacher_action["done"].same_action == 1
    table = agreement_table(report)
    assert "| navigate | 1 | 1 | 0 |" in table and "| **all** | 4 | 3 | 2 (50.0%) |" in table
    assert report.constant_baseline() == ("done", 2)
    assert "Answering done() every time would score 2 (50.0%)." in table


def test_records_get_the_node_inputs_and_unscorable_ones_are_refused(held_out):
    row = load_traces(held_out)[1]
    inp = record_input(row, base_seed=7)
    assert inp.valid_object_ids == {5} and inp.request_id == "val-1-1-2" and inp.image_rgb.shape == (16, 16, 3)
    assert inp.seed == record_input(row, base_seed=7).seed != record_input(row, base_seed=8).seed
    with pytest.raises(TrainingError, match="does not parse"):
        decision_agreement([{**row, "response_text": "<ACTION>navigate(9)</ACTION>"}], TeacherBackend())
    with pytest.raises(TrainingError, match="no records"):
        decision_agreement([], TeacherBackend())


def test_the_command_refuses_an_unknown_decider_parameter(held_out, capsys):
    assert main(["eval", "decisions", "--traces", str(held_out), "--decider-param", "sampling.temprature=0.1"]) == 1
    assert "sampling.temprature" in capsys.readouterr().err


@pytest.mark.slow
def test_the_command_scores_the_embedded_model_through_llama_cpp(held_out, tmp_path, capsys):
    out = tmp_path / "report.json"
    assert main(["eval", "decisions", "--traces", str(held_out), "--limit", "2", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["records"] == 2 and report["valid"] == 2  # the grammar admits only allowed actions
    assert report["generated_tokens"] > 0 and report["seconds_per_decision"] > 0
    assert "| **all** | 2 |" in capsys.readouterr().out


def check_row(target: str, near: str, answer: str, step: int) -> dict:
    """A target check record as `train traces` writes it (prompting.check's lines)."""
    text = "\n".join(["OBJECTIVE: Find and navigate to the closest: toilet", f"TARGET: {target}, 0.8 m from you",
                      f"Objects within 1.0 m of it: {near}", f"QUESTION: Is {target} toilet? Answer yes or no."])
    return {"episode_id": "val-2-0", "home_id": "home2", "step": step, "prompt_text": text, "response_text": answer,
            "valid_object_ids": [20], "valid_room_ids": [], "image_path": "", "panorama_path": "", "check": True,
            "request_id": f"val-2-0-check1x{step}"}


def test_target_checks_are_scored_apart_by_the_teachers_yes_or_no(held_out):
    rows = [dict(row) for row in load_traces(held_out)]
    rows += [check_row("toilet_O(20)", "towel_O(18)", "yes", 0), check_row("towel_O(18)", "toilet_O(20)", "no", 1),
             check_row("mirror_O(21)", "none", "yes", 2)]  # a wrong label: the teacher itself says no there
    report = decision_agreement(rows, TeacherBackend())
    assert (report.records, report.exact) == (4, 4)
    assert report.checks == {"yes": {"yes": 1, "no": 1}, "no": {"no": 1}}
    table = agreement_table(report)
    assert "Target checks the teacher answered yes: 2; student answered no 1, yes 1." in table
    only_checks = decision_agreement(rows[4:], TeacherBackend())
    assert (only_checks.records, only_checks.checks) == (0, report.checks)
    assert agreement_table(only_checks).startswith("Target checks the teacher answered yes: 2;")
    with pytest.raises(TrainingError, match="not yes or no"):
        decision_agreement([{**rows[-1], "response_text": "maybe"}], TeacherBackend())
