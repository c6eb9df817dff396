"""Decider faults through the real graph: junk answers, a server that is down or slow, bad model files.

The prompts are the real ones: the first 30 s of the quadruped bag go through the republisher,
builder, composer and navigator, and the vlm_decider node asks an OpenAI-compatible server on
loopback whose answers the test scripts (tests/faults/chat_server.py). What must hold: a bad
answer or a failed request becomes an invalid Decision with its reason, the navigator re-asks
(feeding the reason back) and after `max_invalid_retries` falls back to acting without the
decider, and the next good answer is acted on. Model files that cannot load fail at start-up.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from localnav_ros.decider import DeciderError
from localnav_ros.runtime import InProcessRuntime
from nodes.registry import REPLAY_NODES, build_nodes
from nodes.vlm_decider import VlmDeciderNode
from tests.faults.bag_streams import GraphRun, bag_time_s, first_seconds, run_graph
from tests.faults.chat_server import ChatServer, Reply

DECISION = "/localnav/decision"
GOAL = "/localnav/point_goal"


def run_with_server(server: ChatServer, timeout_s: float = 5.0,
                    on_decision: Callable[[Any], None] | None = None) -> GraphRun:
    """The replay graph with the decider asking `server` (one attempt per request, no backoff)."""
    items = first_seconds(30.0)
    decider = {"backend": "openai", "openai.base_url": server.url, "openai.max_retries": 0,
               "openai.timeout_s": timeout_s, "openai.backoff_s": 0.0}
    # The scripted server's last answer is done(), taken at once: the target check has tests of its own.
    navigator = {"goal_timeout_s": 10.0, "check_before_done": False, "check_on_arrival": False}
    return run_graph(items, overrides={"vlm_decider": decider, "navigator": navigator},
                     taps=(DECISION, GOAL),
                     prepare=(lambda runtime, _: runtime.subscribe(DECISION, on_decision)) if on_decision else None)


def stamps_s(run: GraphRun, topic: str) -> list[float]:
    return [bag_time_s(m) for m in run.taps[topic]]


@pytest.fixture
def server():
    scripted = []

    def make(script: list[str | float]) -> ChatServer:
        scripted.append(ChatServer(script))
        return scripted[-1]

    yield make
    for s in scripted:
        s.close()


@pytest.mark.slow  # replays 30 s of the bag through five nodes
def test_junk_empty_and_hallucinated_answers_are_invalid_with_reasons_then_the_fallback_acts(server):
    chat = server(["I would walk over to the chair.", "<ACTION>navigate(999)</ACTION>", "", "<ACTION>fly(3)</ACTION>"])
    chat.start()
    run = run_with_server(chat)
    assert run.callback_errors() == {}
    decisions = run.taps[DECISION]
    assert [d.valid for d in decisions] == [False, False, False, False, True]
    reasons = [d.invalid_reason for d in decisions[:4]]
    assert reasons[0] == reasons[2] == "no <ACTION> tag in the answer"
    assert reasons[1].startswith("object id 999 is not in the prompt; valid object ids: [")
    assert reasons[3].startswith("unknown action 'fly'")
    assert "object id 999 is not in the prompt" in chat.prompt_text(2), "the reason goes back to the model"
    # Four invalid answers in a row (max_invalid_retries = 3): the navigator acts without the decider
    # at once, and asks again when that action ends.
    decided_at = stamps_s(run, DECISION)
    assert decided_at[0] == decided_at[3] and stamps_s(run, GOAL)[0] == decided_at[3]
    assert decided_at[4] > decided_at[3]
    (task,) = run.tasks()
    assert task.succeeded and task.reason == "done" and task.queries == 5
    assert run.nodes["vlm_decider"].counts == {"valid": 1, "invalid": 4, "errors": 0}


@pytest.mark.slow  # replays 30 s of the bag through five nodes
def test_malformed_replies_and_http_errors_are_invalid_decisions_and_the_node_lives_on(server):
    chat = server([Reply.of_json({"choices": [{"message": {"content": 5}}]}), Reply(200, b"<html>Bad Gateway</html>"),
                   Reply.of_json({"usage": "n/a"}), Reply(418, b"I'm a teapot\n")])
    chat.start()
    run = run_with_server(chat)
    assert run.callback_errors() == {}
    decisions = run.taps[DECISION]
    assert [d.valid for d in decisions] == [False, False, False, False, True]
    reasons = [d.invalid_reason for d in decisions[:4]]
    assert "choices[0].message.content = 5 (int), not a string" in reasons[0]
    assert "answered with a body that is not JSON (JSONDecodeError), starting b'<html>" in reasons[1]
    assert "answered without choices[0].message.content: {'usage': 'n/a'}" in reasons[2]
    assert "answered HTTP 418: I'm a teapot; check" in reasons[3]
    assert all("\n" not in reason for reason in reasons)
    assert stamps_s(run, GOAL)[0] == stamps_s(run, DECISION)[3], "the fallback moves on without the decider"
    (task,) = run.tasks()
    assert task.succeeded and task.queries == 5
    assert run.nodes["vlm_decider"].counts == {"valid": 1, "invalid": 4, "errors": 4}


@pytest.mark.slow  # replays 30 s of the bag through five nodes
def test_a_server_that_is_down_gives_invalid_decisions_the_fallback_then_recovery_once_it_is_up(server):
    chat = server([])
    failures = []

    def come_up_after_four_failures(decision) -> None:  # noqa: ANN001 - localnav_msgs/Decision
        failures.append(decision.invalid_reason)
        if len(failures) == 4:
            chat.start()

    run = run_with_server(chat, on_decision=come_up_after_four_failures)
    decisions = run.taps[DECISION]
    assert [d.valid for d in decisions] == [False, False, False, False, True]
    assert all("failed 1 times, last with URLError" in d.invalid_reason for d in decisions[:4])
    assert stamps_s(run, GOAL)[0] == stamps_s(run, DECISION)[3], "the fallback moves on without the decider"
    assert len(chat.bodies) == 1 and decisions[4].action == "done"
    (task,) = run.tasks()
    assert task.succeeded and task.queries == 5
    assert run.nodes["vlm_decider"].counts == {"valid": 1, "invalid": 4, "errors": 4}
    assert run.callback_errors() == {}


@pytest.mark.slow  # replays 30 s of the bag through five nodes
def test_a_request_that_times_out_is_invalid_and_the_next_request_is_answered(server):
    chat = server([1.5])  # the first request takes 1.5 s; the client waits 0.3 s
    chat.start()
    run = run_with_server(chat, timeout_s=0.3)
    first, second = run.taps[DECISION][:2]
    assert not first.valid and "last with TimeoutError" in first.invalid_reason
    assert second.valid and second.action == "done"
    (task,) = run.tasks()
    assert task.succeeded and task.queries == 2
    assert run.callback_errors() == {}


def test_a_missing_model_file_stops_the_graph_at_start_up_naming_it(tmp_path):
    missing = tmp_path / "models" / "vlm.gguf"
    with pytest.raises(DeciderError, match=f"model file {missing} does not exist"):
        build_nodes(InProcessRuntime(), REPLAY_NODES, {"vlm_decider": {"llama_cpp.model_path": str(missing)}})


def test_a_model_file_of_random_bytes_fails_at_start_up_as_not_gguf(tmp_path):
    path = tmp_path / "vlm.gguf"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 1 << 20, dtype=np.uint8).tobytes())
    with pytest.raises(DeciderError, match="is not a GGUF file"):
        VlmDeciderNode(InProcessRuntime(), **{"backend": "llama_cpp", "llama_cpp.model_path": str(path)})


def test_a_gguf_header_followed_by_random_bytes_fails_at_start_up(tmp_path):
    pytest.importorskip("llama_cpp", reason="llama-cpp-python is not installed")
    from localnav_ros.decider.llama_loading import default_model_path

    path = tmp_path / "vlm.gguf"
    header = default_model_path().read_bytes()[:24]  # the embedded model's own valid header
    path.write_bytes(header + np.random.default_rng(0).integers(0, 256, 4 << 20, dtype=np.uint8).tobytes())
    with pytest.raises(DeciderError, match=f"model file {path} has a truncated or corrupt GGUF header"):
        VlmDeciderNode(InProcessRuntime(), **{"backend": "llama_cpp", "llama_cpp.model_path": str(path)})


def test_a_truncated_lora_adapter_fails_at_start_up_instead_of_crashing_at_the_first_decision(tmp_path):
    pytest.importorskip("llama_cpp", reason="llama-cpp-python is not installed")
    from localnav_ros.decider.llama_loading import EMBEDDED_ADAPTER_PATH

    path = tmp_path / "adapter.gguf"
    path.write_bytes(EMBEDDED_ADAPTER_PATH.read_bytes()[:-4096])
    with pytest.raises(DeciderError, match=f"LoRA adapter file {path} is truncated: tensor '.*' ends at byte"):
        VlmDeciderNode(InProcessRuntime(), **{"backend": "llama_cpp", "llama_cpp.lora_path": str(path)})
