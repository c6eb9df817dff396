"""The vlm_decider node answers Prompt messages with Decision messages, in-process."""

import numpy as np
import pytest

from localnav_ros.decider import RecordedAnswer, write_trace
from localnav_ros.msgs import header, make, numpy_to_image
from localnav_ros.runtime import InProcessRuntime, RuntimeGraphError
from nodes.vlm_decider import VlmDeciderNode


def _prompt(request_id, image=None):
    fields = {}
    if image is not None:
        fields["image"] = numpy_to_image(image, "rgb8", header(0, "camera"))
    return make(
        "localnav_msgs/msg/Prompt", header=header(0, "map"), request_id=request_id,
        text="find a sofa", valid_object_ids=np.array([6, 12], dtype=np.uint32),
        valid_room_ids=np.array([1], dtype=np.uint32), **fields,
    )


@pytest.fixture
def graph(tmp_path):
    trace = tmp_path / "trace.jsonl"
    write_trace(trace, [RecordedAnswer("q0", "<ACTION>navigate(appliances_O(12))</ACTION>", 90, 9)])
    runtime = InProcessRuntime()
    node = VlmDeciderNode(runtime, **{"backend": "replay", "replay.trace_path": str(trace)})
    decisions = []
    runtime.subscribe("/localnav/decision", decisions.append)
    return runtime, node, decisions


def test_a_prompt_is_answered_with_its_parsed_decision(graph):
    runtime, node, decisions = graph
    runtime.publish("/localnav/prompt", _prompt("q0", np.zeros((4, 6, 3), np.uint8)), 5_000)
    runtime.spin_until(10_000)
    (decision,) = decisions
    assert (decision.request_id, decision.action, decision.argument, decision.valid) == (
        "q0", "navigate", "12", True
    )
    assert (decision.prompt_tokens, decision.generated_tokens, decision.backend) == (90, 9, "replay")
    assert decision.header.stamp.nanosec == 5_000 and decision.header.frame_id == "map"
    assert node.counts == {"valid": 1, "invalid": 0, "errors": 0}


def test_a_decider_error_becomes_an_invalid_decision_with_the_reason(graph):
    runtime, node, decisions = graph
    runtime.publish("/localnav/prompt", _prompt("never-recorded"), 0)
    runtime.spin_until(1)
    (decision,) = decisions
    assert not decision.valid and "no recorded answer for request_id 'never-recorded'" in decision.invalid_reason
    assert node.counts == {"valid": 0, "invalid": 1, "errors": 1}


def test_every_config_field_is_a_declared_parameter(graph):
    _, node, _ = graph
    assert node.get_parameter("sampling.temperature").value == 0.7
    assert node.get_parameter("llama_cpp.reuse_prefix").value is True


def test_a_mistyped_parameter_is_refused():
    with pytest.raises(RuntimeGraphError, match="parameter 'sampling.top_k' must be int"):
        VlmDeciderNode(InProcessRuntime(), **{"backend": "replay", "sampling.top_k": "20"})
