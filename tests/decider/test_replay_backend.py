"""The replay backend answers from a trace file or a bag, keyed by request id."""

import pytest

from localnav_ros.decider import (
    DeciderConfig,
    DeciderError,
    DecisionInput,
    RecordedAnswer,
    ReplayConfig,
    make_backend,
    read_trace,
    write_trace,
)

RECORDED = [
    RecordedAnswer("ep0-q0", "<ACTION>navigate(O(6))</ACTION>", 120, 14, 0.4, 0.3),
    RecordedAnswer("ep0-q1", "<ACTION>explore(R(9))</ACTION>"),
]


def _input(request_id):
    return DecisionInput(
        text="prompt", valid_object_ids=frozenset({6}), valid_room_ids=frozenset({1}),
        request_id=request_id,
    )


def test_a_trace_round_trips(tmp_path):
    path = tmp_path / "trace.jsonl"
    write_trace(path, RECORDED)
    assert read_trace(path) == {answer.request_id: answer for answer in RECORDED}


def test_replayed_answers_are_reparsed_against_the_current_ids(tmp_path):
    path = tmp_path / "trace.jsonl"
    write_trace(path, RECORDED)
    backend = make_backend(DeciderConfig(backend="replay", replay=ReplayConfig(trace_path=str(path))))
    first = backend.decide(_input("ep0-q0"))
    assert (first.action, first.argument, first.valid, first.backend) == ("navigate", "6", True, "replay")
    assert (first.prompt_tokens, first.generated_tokens) == (120, 14)
    second = backend.decide(_input("ep0-q1"))
    assert not second.valid and "room id 9 is not in the prompt" in second.invalid_reason


def test_an_unrecorded_request_is_a_clear_error(tmp_path):
    path = tmp_path / "trace.jsonl"
    write_trace(path, RECORDED)
    backend = make_backend(DeciderConfig(backend="replay", replay=ReplayConfig(trace_path=str(path))))
    with pytest.raises(DeciderError, match="no recorded answer for request_id 'ep9-q0'.*2 recorded"):
        backend.decide(_input("ep9-q0"))


def test_a_bad_trace_line_names_the_line(tmp_path):
    path = tmp_path / "trace.jsonl"
    path.write_text('{"request_id": "a", "raw_text": "x"}\n{"raw_text": "no id"}\n')
    with pytest.raises(DeciderError, match="trace.jsonl:2 is not a trace record"):
        read_trace(path)


def test_a_request_recorded_twice_in_a_trace_is_refused(tmp_path):
    path = tmp_path / "trace.jsonl"
    write_trace(path, [RECORDED[0], RECORDED[0]])
    with pytest.raises(DeciderError, match="records request_id 'ep0-q0' twice"):
        read_trace(path)


def test_replay_needs_exactly_one_source(tmp_path):
    with pytest.raises(DeciderError, match="exactly one of trace_path and bag_path"):
        make_backend(DeciderConfig(backend="replay"))


def test_answers_replay_from_a_bags_decision_topic(tmp_path):
    from localnav_ros.bags import BagWriter
    from localnav_ros.msgs import make

    bag = tmp_path / "run"
    with BagWriter(bag) as writer:
        for stamp_ns, (request_id, text) in enumerate(
            [("q0", "<ACTION>done()</ACTION>"), ("q1", "<ACTION>find_new_rooms()</ACTION>"),
             ("q0", "<ACTION>navigate(6)</ACTION>")]
        ):
            decision = make("localnav_msgs/msg/Decision", request_id=request_id, raw_text=text,
                            prompt_tokens=50 + stamp_ns)
            writer.write("/localnav/decision", "localnav_msgs/msg/Decision", stamp_ns, decision)
    backend = make_backend(DeciderConfig(backend="replay", replay=ReplayConfig(bag_path=str(bag))))
    retried = backend.decide(_input("q0"))
    assert (retried.action, retried.prompt_tokens) == ("navigate", 52)
    assert backend.decide(_input("q1")).action == "find_new_rooms"


def test_a_bag_without_decisions_is_a_clear_error(tmp_path):
    from localnav_ros.bags import BagWriter
    from localnav_ros.msgs import make

    bag = tmp_path / "empty"
    with BagWriter(bag) as writer:
        writer.write("/other", "localnav_msgs/msg/Decision", 0, make("localnav_msgs/msg/Decision"))
    with pytest.raises(DeciderError, match="holds no decisions on topic '/localnav/decision'"):
        make_backend(DeciderConfig(backend="replay", replay=ReplayConfig(bag_path=str(bag))))


def test_an_unknown_backend_name_lists_the_known_ones():
    with pytest.raises(DeciderError, match="unknown decider backend 'gpt'.*'llama_cpp'"):
        make_backend(DeciderConfig(backend="gpt"))
