"""Traces: privileged teacher episodes become a trace folder that `datasets` loads and SFT reads.

The slow tests share one real run: three episodes of the train split, one per home (seed 2:
three of the smallest train homes, 4-5 rooms), through the whole in-process graph with the
teacher backend. The decider node's decision_message is wrapped (the real one still runs) to see exactly
which Prompt each Decision answered. Which episodes the teacher wins changes as the teacher
does, so the run's tests hold for any outcome; the fast tests drop a failed episode for sure.
"""

import json
from collections import Counter

import cv2
import numpy as np
import pytest

from localnav_ros.decider import DecisionInput, parse_answer
from localnav_ros.decider.chat import build_messages
from localnav_ros.decider.parser import parse_check
from localnav_ros.harness.scenarios import episode_tasks
from localnav_ros.msgs import image_to_rgb, make, numpy_to_image
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.training import (
    MANIFEST_FILE,
    TRACES_FILE,
    TraceRecord,
    TraceTap,
    TrainingError,
    collect_traces,
    load_traces,
    split_by_home,
    to_chat_examples,
    write_traces,
)
from localnav_ros.training.agreement import record_input
from localnav_ros.training.traces import Exchange, episode_records, in_order, relabelling_teacher

SEED, EPISODES = 2, 3
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(folder, manifest, [(Prompt the decider received, Decision it published)]) of the real run."""
    import nodes.vlm_decider as decider_node

    answered = []
    original = decider_node.decision_message

    def recording(result, prompt, stamp_ns):
        decision = original(result, prompt, stamp_ns)
        answered.append((prompt, decision))
        return decision

    folder = tmp_path_factory.mktemp("traces")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(decider_node, "decision_message", recording)
        manifest = collect_traces("train", EPISODES, SEED, "teacher", folder, episodes_per_home=1)
    return folder, manifest, answered


def answered_by_episode(answered):
    out = {}
    for prompt, decision in answered:
        out.setdefault(decision.request_id.rsplit("-", 1)[0], []).append((prompt, decision))
    return out


def rows(folder):
    return [json.loads(line) for line in (folder / TRACES_FILE).read_text().splitlines()]


@pytest.mark.slow
def test_the_folder_loads_with_datasets_and_the_manifest_says_how_it_was_made(run):
    from datasets import load_dataset

    folder, manifest, _ = run
    dataset = load_dataset("json", data_files=str(folder / TRACES_FILE), split="train")
    assert len(dataset) == manifest.decisions_kept > 0
    assert set(dataset.column_names) == set(TraceRecord.__dataclass_fields__)
    written = json.loads((folder / MANIFEST_FILE).read_text())
    assert written["backend"] == "teacher" and written["split"] == "train" and written["seed"] == SEED
    assert written["episodes_run"] == EPISODES and written["revision"]
    assert written["home_seeds"] == [task.home_seed for _, task in episode_tasks("train", EPISODES, SEED, 1)]
    assert written["success_rate"] == pytest.approx(written["successful_episodes"] / EPISODES)


@pytest.mark.slow
def test_each_image_is_the_png_the_decider_received_at_the_composer_size(run):
    folder, _, answered = run
    by_episode = answered_by_episode(answered)
    for row in rows(folder):
        prompt, _ = by_episode[row["episode_id"]][row["step"]]
        assert (folder / row["image_path"]).read_bytes()[:8] == PNG_MAGIC
        image = cv2.imread(str(folder / row["image_path"]))[:, :, ::-1]
        assert image.shape == (360, 640, 3)  # the composer's image_width_px x image_height_px
        assert np.array_equal(image, image_to_rgb(prompt.image))  # lossless: the drawn ids survive
        if int(prompt.panorama.width):
            panorama = cv2.imread(str(folder / row["panorama_path"]))[:, :, ::-1]
            assert panorama.shape[0] == 180 and panorama.shape[1] % 320 == 0  # views of 320x180 side by side
            assert np.array_equal(panorama, image_to_rgb(prompt.panorama))
        else:
            assert row["panorama_path"] == ""


@pytest.mark.slow
def test_prompts_are_what_the_decider_received_and_responses_parse_to_its_actions(run):
    folder, _, answered = run
    by_episode = answered_by_episode(answered)
    for row in rows(folder):
        prompt, decision = by_episode[row["episode_id"]][row["step"]]
        assert row["prompt_text"] == prompt.text
        assert row["valid_object_ids"] == list(prompt.valid_object_ids)
        assert row["valid_room_ids"] == list(prompt.valid_room_ids)
        assert row["response_text"] == decision.raw_text
        assert record_input({**row, "image_path": "", "panorama_path": ""}, 0).request_id == decision.request_id
        assert row["check"] == bool(prompt.check) and row["request_id"] == decision.request_id
        if row["check"]:  # a target check's question: yes or no
            parsed = parse_check(row["response_text"])
        else:
            parsed = parse_answer(row["response_text"], frozenset(row["valid_object_ids"]), frozenset(row["valid_room_ids"]))
        assert parsed.valid and (parsed.action, parsed.argument) == (decision.action, decision.argument)


@pytest.mark.slow
def test_only_successful_episodes_are_kept_and_every_decision_of_theirs_is(run):
    folder, manifest, answered = run
    by_episode = answered_by_episode(answered)
    succeeded = {e["episode_id"] for e in manifest.episodes if e["success"]}
    failed = {e["episode_id"] for e in manifest.episodes if not e["success"]}
    assert succeeded, f"the teacher won no episode of seed {SEED} ({manifest.episodes}); nothing to check"
    assert {row["episode_id"] for row in rows(folder)} == succeeded
    assert all(row["outcome"] == "success" for row in rows(folder))
    assert manifest.dropped.get("failed_episode_decision", 0) == sum(len(by_episode.get(e, [])) for e in failed)
    assert manifest.decisions_kept == sum(len(by_episode.get(e, [])) for e in succeeded)
    assert (manifest.successful_episodes, manifest.failed_episodes) == (len(succeeded), len(failed))


@pytest.mark.slow
def test_split_by_home_never_puts_a_home_on_both_sides(run):
    folder, _, _ = run
    dataset = load_traces(folder)
    assert len(set(dataset["home_id"])) >= 2, f"the teacher won fewer than two homes of seed {SEED}; pick another"
    for seed in range(5):
        splits = split_by_home(dataset, validation_fraction=0.5, seed=seed)
        train, validation = set(splits["train"]["home_id"]), set(splits["validation"]["home_id"])
        assert train and validation and not train & validation
        assert len(splits["train"]) + len(splits["validation"]) == len(dataset)


@pytest.mark.slow
def test_sft_prompts_tokenize_exactly_as_llama_cpp_evaluates_them(run, smollm_tokenizer):
    from localnav_ros.decider import LlamaCppConfig, ResponseFormat, SamplingConfig
    from localnav_ros.decider.llama_cpp_backend import LlamaCppBackend

    folder, _, _ = run
    dataset = load_traces(folder)
    backend = LlamaCppBackend(LlamaCppConfig(), SamplingConfig(), ResponseFormat())
    try:
        for row, example in zip(dataset, to_chat_examples(dataset)):
            sft = smollm_tokenizer.apply_chat_template(example["prompt"], add_generation_prompt=True, tokenize=True)
            sft = sft["input_ids"] if hasattr(sft, "keys") else sft
            assert list(sft) == backend.prompt_tokens(DecisionInput(text=row["prompt_text"]))
    finally:
        backend.close()


@pytest.mark.slow
def test_vision_examples_hold_the_images_and_text_the_backends_send_in_their_order(run):
    folder, _, answered = run
    by_episode = answered_by_episode(answered)
    dataset = load_traces(folder)
    assert any(dataset["panorama_path"]), "no decision followed a look-around; the panorama goes unchecked"
    for row, example in zip(dataset, to_chat_examples(dataset, with_images=True)):
        prompt, _ = by_episode[row["episode_id"]][row["step"]]
        panorama = image_to_rgb(prompt.panorama) if int(prompt.panorama.width) else None
        sent = DecisionInput(text=prompt.text, image_rgb=image_to_rgb(prompt.image), panorama_rgb=panorama)
        parts = build_messages(sent, with_images=True)[0]["content"]
        content = example["prompt"][0]["content"]
        assert [p["type"] for p in content] == [{"image_url": "image"}.get(p["type"], p["type"]) for p in parts]
        assert content[-1]["text"] == parts[-1]["text"]
        assert len(example["images"]) == len(sent.images_rgb())
        for decoded, original in zip(example["images"], sent.images_rgb()):
            assert np.array_equal(np.asarray(decoded.convert("RGB")), original)


def prompt_msg(request_id, text, image=None, encoding="rgb8"):
    fields = {"request_id": request_id, "text": text, "valid_object_ids": [1, 2], "valid_room_ids": [0]}
    if image is not None:
        fields["image"] = numpy_to_image(image, encoding, make("std_msgs/msg/Header"))
    return make("localnav_msgs/msg/Prompt", **fields)


def decision_msg(request_id, raw_text, valid=True):
    return make("localnav_msgs/msg/Decision", request_id=request_id, raw_text=raw_text, valid=valid,
                action="navigate" if valid else "", argument="2" if valid else "")


def test_the_tap_pairs_prompts_with_decisions_by_request_id_and_counts_strays():
    runtime = InProcessRuntime()
    tap = TraceTap()
    tap.attach(runtime)
    for msg in (prompt_msg("ep-a-0", "first"), prompt_msg("ep-a-1", "second"), prompt_msg("ep-b-0", "never answered")):
        runtime.publish("/localnav/prompt", msg)
    for msg in (decision_msg("ep-a-1", "navigate(2)"), decision_msg("ep-a-0", "navigate(1)"), decision_msg("ep-x-0", "done()")):
        runtime.publish("/localnav/decision", msg)
    runtime.spin_for(0.1)
    assert [(e.episode_id, e.prompt.text, e.decision.raw_text) for e in tap.exchanges] == [
        ("ep-a", "second", "navigate(2)"), ("ep-a", "first", "navigate(1)"),
    ]
    assert tap.dropped == {"decision_without_prompt": 1}
    assert tap.unanswered == 1


def test_episode_records_write_the_frame_losslessly_and_leave_out_invalid_answers_and_bad_images(tmp_path):
    (tmp_path / "images").mkdir()
    frame = np.random.default_rng(0).integers(0, 256, (36, 64, 3), dtype=np.uint8)
    exchanges = [
        Exchange(prompt_msg("ep-a-0", "p0", frame), decision_msg("ep-a-0", "navigate(2)")),
        Exchange(prompt_msg("ep-a-1", "p1", frame), decision_msg("ep-a-1", "go left", valid=False)),
        Exchange(prompt_msg("ep-a-2", "p2"), decision_msg("ep-a-2", "navigate(2)")),
        Exchange(prompt_msg("ep-a-3", "p3", frame[:, :, 0], "mono8"), decision_msg("ep-a-3", "navigate(1)")),
    ]
    dropped = Counter()
    records = episode_records(exchanges, True, tmp_path, "home-a", "train", "a sofa", dropped)
    assert [(r.step, r.prompt_text, r.response_text) for r in records] == [(0, "p0", "navigate(2)"), (2, "p2", "navigate(2)")]
    assert dropped == {"invalid_decision": 1, "bad_image": 1}
    assert np.array_equal(cv2.imread(str(tmp_path / records[0].image_path))[:, :, ::-1], frame)
    assert records[0].panorama_path == "" and records[1].image_path == ""


def test_a_failed_episode_gives_no_records_and_counts_its_decisions(tmp_path):
    (tmp_path / "images").mkdir()
    frame = np.zeros((36, 64, 3), dtype=np.uint8)
    exchanges = [Exchange(prompt_msg(f"ep-b-{n}", "p", frame), decision_msg(f"ep-b-{n}", "navigate(2)")) for n in range(3)]
    dropped = Counter()
    assert episode_records(exchanges, False, tmp_path, "home-b", "train", "a sofa", dropped) == []
    assert dropped == {"failed_episode_decision": 3}
    assert not any((tmp_path / "images").iterdir())


def test_collect_traces_refuses_no_episodes_and_a_folder_that_holds_traces(tmp_path):
    with pytest.raises(TrainingError, match="at least one episode"):
        collect_traces("train", 0, 0, "teacher", tmp_path)
    (tmp_path / TRACES_FILE).write_text("")
    with pytest.raises(TrainingError, match="choose a new --out folder"):
        collect_traces("train", 1, 0, "teacher", tmp_path)


@pytest.mark.slow
def test_relabelling_keeps_a_failed_students_prompts_with_the_answers_the_graphs_teacher_gave(run, tmp_path):
    _, _, answered = run
    episode, pairs = next(iter(answered_by_episode(answered).items()))
    # A student that answered every one of these prompts wrongly, in an episode that failed.
    exchanges = [Exchange(prompt, decision_msg(decision.request_id, "go left", valid=False))
                 for prompt, decision in pairs]
    (tmp_path / "images").mkdir()
    dropped = Counter()
    records = episode_records(exchanges, False, tmp_path, "home", "train", "goal", dropped, relabelling_teacher())
    assert not dropped
    assert [r.response_text for r in records] == [decision.raw_text for _, decision in pairs]
    assert {r.outcome for r in records} == {"relabelled"} and records[0].episode_id == episode
    write_traces(records, tmp_path)
    assert len(load_traces(tmp_path)) == len(records)  # SFT keeps relabelled records of a failed episode


def test_results_that_finish_out_of_order_come_out_in_task_order():
    finished = [(2, "c"), (0, "a"), (3, "d"), (1, "b")]
    assert list(in_order(iter(finished))) == ["a", "b", "c", "d"]


@pytest.mark.slow
def test_two_workers_write_the_folder_one_process_writes(run, tmp_path):
    from localnav_ros.harness.executors import ProcessExecutor

    folder, manifest, _ = run
    workers = ProcessExecutor(2)
    try:
        parallel = collect_traces("train", EPISODES, SEED, "teacher", tmp_path, episodes_per_home=1, executor=workers)
    finally:
        workers.close()
    assert (tmp_path / TRACES_FILE).read_text() == (folder / TRACES_FILE).read_text()
    assert parallel.episodes == manifest.episodes
    assert sorted(p.name for p in (tmp_path / "images").iterdir()) == sorted(p.name for p in (folder / "images").iterdir())


@pytest.mark.slow
def test_counterfactual_checks_leave_the_episodes_as_they_were_and_the_teacher_turns_other_labels_down(run, tmp_path):
    folder, manifest, _ = run
    with_negatives = collect_traces("train", EPISODES, SEED, "teacher", tmp_path, episodes_per_home=1,
                                    check_negatives=2)
    real = [r for r in rows(tmp_path) if r["outcome"] != "counterfactual"]
    assert real == rows(folder)  # the same records, the same images: the questions changed nothing the run did
    for plain, extra in zip(manifest.episodes, with_negatives.episodes, strict=True):
        assert (extra["episode_id"], extra["success"], extra["decisions"]) == (
            plain["episode_id"], plain["success"], plain["decisions"])
        assert extra["kept"] - plain["kept"] == extra["counterfactual_checks"] and not plain["counterfactual_checks"]
    negatives = [r for r in rows(tmp_path) if r["outcome"] == "counterfactual"]
    checks = {r["request_id"]: r for r in real if r["check"]}
    assert negatives and len(negatives) == 2 * len(checks) and with_negatives.check_negatives == 2
    for record in negatives:
        checked = checks[record["request_id"].rsplit("x", 1)[0]]
        assert record["check"] and record["episode_id"] == checked["episode_id"] and record["valid_object_ids"]
        target_line = record["prompt_text"].splitlines()[1]
        label = target_line.removeprefix("TARGET: ").split("_O(")[0]
        if label != checked["prompt_text"].splitlines()[1].removeprefix("TARGET: ").split("_O(")[0]:
            assert record["response_text"] == "no", target_line
