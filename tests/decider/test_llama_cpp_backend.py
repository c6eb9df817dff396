"""The llama.cpp backend on the real embedded GGUF (SmolLM2-135M-Instruct, Q4_1)."""

import dataclasses
from pathlib import Path

import pytest

from localnav_ros.decider import (
    DeciderConfig,
    DeciderError,
    DecisionInput,
    LlamaCppConfig,
    ResponseFormat,
    SamplingConfig,
    make_backend,
)
from localnav_ros.decider.config import EMBEDDED_ADAPTER
from localnav_ros.decider.llama_cpp_backend import models_kept_loaded
from localnav_ros.decider.llama_loading import (
    EMBEDDED_ADAPTER_PATH,
    EMBEDDED_CHECK_ADAPTER_PATH,
    adapter_path,
    check_adapter_path,
)
from localnav_ros.prompting import prompt_text
from localnav_ros.scene_graph.types import ObjectNode, RoomNode, SceneGraph

llama_cpp = pytest.importorskip("llama_cpp", reason="llama-cpp-python is not installed")

SHORT = ResponseFormat(history_max_chars=24, reasoning_max_chars=48)
NO_COT = ResponseFormat(chain_of_thought=False)
ROOMS = {1: "kitchen", 2: "living room"}
OBJECTS = {6: "fridge", 12: "sofa", 31: "chair"}


def _backend(response=SHORT, **llama_options):
    llama = LlamaCppConfig(n_ctx=1024, **llama_options)
    return make_backend(DeciderConfig(backend="llama_cpp", llama_cpp=llama, response=response))


@pytest.fixture(scope="module")
def backend():
    built = _backend()
    yield built
    built.close()


def test_the_loaded_model_has_extra_buffer_types_off(backend):
    assert backend._llm.model_params.use_extra_bufts is False


def test_grammar_constrained_answers_always_name_an_allowed_action(backend, episode_prompt):
    inp = episode_prompt("a sofa", OBJECTS, ROOMS)
    for seed in (1, 2):
        result = backend.decide(dataclasses.replace(inp, seed=seed))
        assert result.valid, (result.raw_text, result.invalid_reason)
        assert result.raw_text.startswith("<HISTORY>")
        if result.action == "navigate":
            assert int(result.argument) in OBJECTS
        if result.action == "explore":
            assert int(result.argument) in ROOMS
        assert result.generated_tokens > 0 and result.backend == "llama_cpp"


def test_the_same_seed_from_the_same_state_gives_the_same_answer(backend, episode_prompt):
    inp = episode_prompt("a chair", OBJECTS, ROOMS)
    backend.reset()
    first = backend.decide(inp)
    backend.reset()
    second = backend.decide(inp)
    assert first.raw_text == second.raw_text


def test_a_kept_model_is_loaded_once_and_answers_as_a_freshly_loaded_one(episode_prompt):
    first_input = episode_prompt("a sofa", OBJECTS, ROOMS)
    second_input = episode_prompt("a chair", {**OBJECTS, 40: "television"}, ROOMS)
    fresh = _backend()
    expected = fresh.decide(second_input)
    fresh.close()
    with models_kept_loaded():
        earlier = _backend()
        earlier.decide(first_input)  # leaves its prompt in the KV cache
        earlier.close()  # a kept model stays loaded
        later = _backend()
        answer = later.decide(second_input)
    assert later._llm is earlier._llm
    assert answer.cached_prompt_tokens == 0 and answer.prompt_tokens == expected.prompt_tokens
    assert (answer.raw_text, answer.generated_tokens) == (expected.raw_text, expected.generated_tokens)
    outside = _backend()
    assert outside._llm is not earlier._llm  # outside the block every backend loads its own
    outside.close()


@pytest.mark.slow
def test_the_next_prompt_reuses_the_cached_prefix(backend, episode_prompt):
    backend.reset()
    first = backend.decide(episode_prompt("a sofa", OBJECTS, ROOMS))
    grown = {**OBJECTS, 40: "television"}
    second_input = episode_prompt("a sofa", grown, ROOMS)
    second = backend.decide(second_input)
    evaluated = llama_cpp.llama_perf_context(backend._llm.ctx).n_p_eval
    tokens_first = backend.prompt_tokens(episode_prompt("a sofa", OBJECTS, ROOMS))
    tokens_second = backend.prompt_tokens(second_input)
    common = next(i for i, (a, b) in enumerate(zip(tokens_first, tokens_second)) if a != b)
    assert first.cached_prompt_tokens == 0
    assert second.cached_prompt_tokens == common
    assert second.prompt_tokens == len(tokens_second)
    assert evaluated == len(tokens_second) - common  # llama.cpp's own count of decoded prompt tokens


@pytest.mark.slow
def test_with_reuse_off_every_prompt_is_evaluated_in_full(episode_prompt):
    backend = _backend(NO_COT, reuse_prefix=False)
    try:
        inp = episode_prompt("a sofa", OBJECTS, ROOMS)
        backend.decide(inp)
        assert backend.decide(inp).cached_prompt_tokens == 0
    finally:
        backend.close()


def test_the_no_cot_variant_answers_with_the_action_tag_only(episode_prompt):
    backend = _backend(NO_COT)
    try:
        result = backend.decide(episode_prompt("a fridge", OBJECTS, ROOMS))
        assert result.valid and result.raw_text.startswith("<ACTION>")
        assert "<REASONING>" not in result.raw_text
    finally:
        backend.close()


@pytest.mark.slow
def test_a_lora_adapter_changes_the_answers(backend, lora_adapter_path, episode_prompt):
    inp = episode_prompt("a sofa", OBJECTS, ROOMS)
    backend.reset()
    base = backend.decide(inp)
    adapted_backend = _backend(lora_path=str(lora_adapter_path))
    try:
        adapted = adapted_backend.decide(inp)
    finally:
        adapted_backend.close()
    assert adapted.valid
    assert adapted.raw_text != base.raw_text


def test_a_prompt_longer_than_the_context_is_refused(backend, episode_prompt):
    inp = episode_prompt("a sofa", {i: "box" for i in range(1, 400)}, ROOMS)
    with pytest.raises(DeciderError, match="exceeds n_ctx=1024"):
        backend.decide(inp)


def test_a_missing_model_file_is_a_clear_error(tmp_path):
    with pytest.raises(DeciderError, match="model file .*missing.gguf does not exist"):
        _backend(model_path=str(tmp_path / "missing.gguf"))


def test_a_file_that_is_not_gguf_is_a_clear_error(tmp_path):
    path = tmp_path / "model.gguf"
    path.write_bytes(b"<html>404 not found</html>" * 10)
    with pytest.raises(DeciderError, match="is not a GGUF file"):
        _backend(model_path=str(path))


def test_a_truncated_model_is_a_clear_error(tmp_path, smollm_path):
    path = tmp_path / "truncated.gguf"
    path.write_bytes(smollm_path.read_bytes()[:3_000_000])
    with pytest.raises(DeciderError, match=r"model file .*truncated.gguf is truncated: tensor '.*' ends at byte \d+"):
        _backend(model_path=str(path))


def test_a_missing_lora_or_mmproj_is_a_clear_error(tmp_path):
    with pytest.raises(DeciderError, match="LoRA adapter file .* does not exist"):
        _backend(lora_path=str(tmp_path / "adapter.gguf"))
    with pytest.raises(DeciderError, match="mmproj file .* does not exist"):
        _backend(mmproj_path=str(tmp_path / "mmproj.gguf"))


def test_a_context_beyond_the_training_length_is_refused():
    with pytest.raises(DeciderError, match="n_ctx=16384 exceeds the 8192 tokens"):
        make_backend(DeciderConfig(llama_cpp=LlamaCppConfig(n_ctx=16384)))


def test_sampling_defaults_are_the_papers():
    assert SamplingConfig() == SamplingConfig(
        temperature=0.7, top_p=0.8, top_k=20, min_p=0.0, repeat_penalty=1.0
    )


def test_an_mmproj_that_is_not_a_projector_fails_at_start_up(smollm_path):
    with pytest.raises(DeciderError, match="mmproj .* does not load for model"):
        _backend(mmproj_path=str(smollm_path))


def test_the_default_adapter_is_the_shipped_student_and_only_on_the_embedded_model():
    gguf = pytest.importorskip("gguf", reason="the gguf package (training extra) is missing")
    assert adapter_path(LlamaCppConfig()) == EMBEDDED_ADAPTER_PATH
    reader = gguf.GGUFReader(str(EMBEDDED_ADAPTER_PATH))
    field = reader.fields["general.type"]
    assert bytes(field.parts[field.data[0]]).decode() == "adapter"
    assert adapter_path(LlamaCppConfig(model_path="/models/vlm/model.gguf")) is None
    assert adapter_path(LlamaCppConfig(lora_path="")) is None
    assert adapter_path(LlamaCppConfig(lora_path="/a/b.gguf")) == Path("/a/b.gguf")



def test_the_shipped_check_adapter_goes_with_the_shipped_student_only():
    assert check_adapter_path(LlamaCppConfig()) == EMBEDDED_CHECK_ADAPTER_PATH
    assert EMBEDDED_CHECK_ADAPTER_PATH.is_file()
    assert check_adapter_path(LlamaCppConfig(lora_path=str(EMBEDDED_ADAPTER_PATH))) == EMBEDDED_CHECK_ADAPTER_PATH
    # another decision adapter, none (an ablation's untrained row) or another model: the checks use lora_path's
    for other in (LlamaCppConfig(lora_path="/a/b.gguf"), LlamaCppConfig(lora_path=""),
                  LlamaCppConfig(model_path="/models/vlm/model.gguf")):
        assert check_adapter_path(other) is None
    assert check_adapter_path(LlamaCppConfig(check_lora_path="")) is None
    assert check_adapter_path(LlamaCppConfig(lora_path="", check_lora_path="/c.gguf")) == Path("/c.gguf")

@pytest.mark.slow
def test_the_shipped_student_answers_in_the_teachers_words_where_the_untrained_model_copies_the_format():
    graph = SceneGraph(stamp_ns=1)
    graph.rooms = {0: RoomNode(0, (0.0, 0.0, 0.0), "", ()), 1: RoomNode(1, (5.0, 0.0, 0.0), "", ())}
    for oid, label, room_id, x in [(1, "bed", 0, 0.5), (2, "chair", 0, 1.0), (3, "sofa", 1, 5.5), (4, "table", 1, 4.5)]:
        graph.objects[oid] = ObjectNode(oid, label, (x, 0.0, 0.4), (x - 0.3, -0.3, 0.0), (x + 0.3, 0.3, 0.8), room_id=room_id)
    answers = {}
    for lora_path in (EMBEDDED_ADAPTER, ""):
        config = DeciderConfig(backend="llama_cpp", llama_cpp=LlamaCppConfig(lora_path=lora_path),
                               sampling=SamplingConfig(temperature=0.0))
        backend = make_backend(config)
        try:
            answers[lora_path] = [backend.decide(DecisionInput(
                text=prompt_text(graph, goal).text, valid_object_ids=frozenset(graph.objects),
                valid_room_ids=frozenset(graph.rooms), request_id=goal)) for goal in ("a sofa", "a piano")]
        finally:
            backend.close()
    student, untrained = answers[EMBEDDED_ADAPTER], answers[""]
    assert all("<REASONING>Goal in the graph:" in answer.raw_text for answer in student)
    assert all("<REASONING>a short reason for the next action" in answer.raw_text for answer in untrained)
    assert (student[0].action, student[0].argument) == ("navigate", "3")  # the listed sofa
    assert student[1].action != "navigate"  # no piano is listed; the untrained model goes to the prompt's example id
    assert (untrained[1].action, untrained[1].argument) == ("navigate", "3")


def test_a_target_check_gets_yes_or_no_from_the_model(backend):
    from localnav_ros.prompting.check import CheckConfig, check_text

    sofa = ObjectNode(12, "sofa", (1.0, 0.0, 0.4), (0.5, -0.4, 0.0), (1.5, 0.4, 0.8), room_id=2)
    graph = SceneGraph(objects={12: sofa},
                       rooms={2: RoomNode(2, (0.0, 0.0, 0.0), "living room")}, agent_position_m=(0.0, 0.0, 0.0))
    text = check_text(graph, 12, "a sofa", CheckConfig())
    for seed in (1, 2, 3):
        result = backend.decide(DecisionInput(text=text, valid_object_ids=frozenset({12}), seed=seed, check=True))
        assert result.valid and result.raw_text in ("yes", "no") and result.action == result.raw_text
        assert result.generated_tokens <= 2


def _check_answers(backend, seeds=range(1, 9)) -> list[str]:
    from localnav_ros.prompting.check import CheckConfig, check_text

    sofa = ObjectNode(12, "sofa", (1.0, 0.0, 0.4), (0.5, -0.4, 0.0), (1.5, 0.4, 0.8), room_id=2)
    graph = SceneGraph(objects={12: sofa},
                       rooms={2: RoomNode(2, (0.0, 0.0, 0.0), "living room")}, agent_position_m=(0.0, 0.0, 0.0))
    text = check_text(graph, 12, "a bed", CheckConfig())
    inputs = [DecisionInput(text=text, valid_object_ids=frozenset({12}), seed=seed, check=True) for seed in seeds]
    return [backend.decide(inp).raw_text for inp in inputs]


@pytest.mark.slow
def test_a_check_adapter_answers_the_checks_and_leaves_the_decisions_to_the_other(lora_adapter_path, episode_prompt):
    decision = episode_prompt("a sofa", OBJECTS, ROOMS)

    def run(**llama_options):
        backend = _backend(**llama_options)
        try:
            return backend.decide(decision), _check_answers(backend), backend.decide(decision)
        finally:
            backend.close()

    expected_decision, shipped_checks, _ = run(check_lora_path="")  # the checks on the shipped adapter
    _, adapted_checks, _ = run(lora_path=str(lora_adapter_path), check_lora_path="")
    assert adapted_checks != shipped_checks  # the adapter moves the answers, or the test could not fail
    first, checks, after_the_checks = run(check_lora_path=str(lora_adapter_path))
    assert checks == adapted_checks
    assert first.raw_text == after_the_checks.raw_text == expected_decision.raw_text
    assert after_the_checks.cached_prompt_tokens == 0  # the swap back emptied the cache


def test_a_check_adapter_that_does_not_fit_is_refused_at_start_up(tmp_path):
    with pytest.raises(DeciderError, match="check LoRA adapter file .* does not exist"):
        _backend(check_lora_path=str(tmp_path / "check.gguf"))
