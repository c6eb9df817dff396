"""The trace dataset: format, loading with `datasets`, split by home, public-set mapping, action repeats."""

import json
from dataclasses import replace

import pytest

from localnav_ros.training import (
    TraceRecord,
    TrainingError,
    load_traces,
    repeat_by_action,
    split_by_home,
    to_chat_examples,
    write_traces,
)

from .conftest import make_records


def test_traces_load_with_every_field_and_absolute_image_paths(trace_folder):
    dataset = load_traces(trace_folder, successful_only=False)
    assert len(dataset) == 18
    row = dataset[0]
    assert set(row) == set(TraceRecord.__dataclass_fields__)
    assert row["image_path"].startswith(str(trace_folder.resolve()))
    assert row["valid_object_ids"] == [1, 2]


def test_records_of_failed_episodes_are_dropped(trace_folder):
    dataset = load_traces(trace_folder)
    assert len(dataset) == 15
    assert "home05" not in set(dataset["home_id"])


def test_split_never_puts_one_home_on_both_sides(tmp_path):
    folder = tmp_path / "traces"
    write_traces(make_records(folder, homes=30, steps=4), folder)
    splits = split_by_home(load_traces(folder), validation_fraction=0.2, seed=3)
    train_homes, val_homes = set(splits["train"]["home_id"]), set(splits["validation"]["home_id"])
    assert train_homes and val_homes
    assert not train_homes & val_homes
    assert len(splits["train"]) + len(splits["validation"]) == 120
    assert len(splits["validation"]) == 4 * len(val_homes)


def test_split_is_the_same_for_the_same_seed_and_differs_for_another(tmp_path):
    folder = tmp_path / "traces"
    write_traces(make_records(folder, homes=30, steps=1), folder)
    dataset = load_traces(folder)
    first = set(split_by_home(dataset, 0.3, seed=0)["validation"]["home_id"])
    again = set(split_by_home(dataset, 0.3, seed=0)["validation"]["home_id"])
    other = set(split_by_home(dataset, 0.3, seed=1)["validation"]["home_id"])
    assert first == again
    assert first != other


def test_two_homes_still_give_both_splits(tmp_path):
    folder = tmp_path / "traces"
    write_traces(make_records(folder, homes=2, steps=2), folder)
    splits = split_by_home(load_traces(folder), validation_fraction=0.01)
    assert len(splits["train"]) == 2 and len(splits["validation"]) == 2


def test_a_single_home_cannot_be_split(tmp_path):
    folder = tmp_path / "traces"
    write_traces(make_records(folder, homes=1, steps=2), folder)
    with pytest.raises(TrainingError, match="at least two homes"):
        split_by_home(load_traces(folder))


def test_a_public_sft_set_loads_through_a_column_mapping(tmp_path):
    path = tmp_path / "objectnav_sft.jsonl"
    rows = [{"question": f"find a bed {i}", "answer": "navigate(7)", "image": "", "scene_id": f"s{i % 3}"} for i in range(6)]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    mapping = {"question": "prompt_text", "answer": "response_text", "image": "image_path", "scene_id": "home_id"}
    dataset = load_traces(path, column_map=mapping)
    assert dataset[0]["prompt_text"] == "find a bed 0"
    assert dataset[0]["response_text"] == "navigate(7)"
    assert sorted(set(dataset["home_id"])) == ["s0", "s1", "s2"]
    assert dataset[0]["outcome"] == "success"


def test_a_public_set_without_home_column_gets_one_home_per_row(tmp_path):
    path = tmp_path / "sft.jsonl"
    path.write_text("".join(json.dumps({"q": f"p{i}", "a": "done()"}) + "\n" for i in range(4)))
    dataset = load_traces(path, column_map={"q": "prompt_text", "a": "response_text"})
    assert len(set(dataset["home_id"])) == 4


def test_a_mapping_naming_an_absent_column_is_an_error(tmp_path):
    path = tmp_path / "sft.jsonl"
    path.write_text(json.dumps({"q": "p", "a": "done()"}) + "\n")
    with pytest.raises(TrainingError, match=r"names columns \['question'\] that .* lacks"):
        load_traces(path, column_map={"question": "prompt_text"})


def test_a_set_without_prompt_column_names_the_remedy(tmp_path):
    path = tmp_path / "sft.jsonl"
    path.write_text(json.dumps({"q": "p", "response_text": "done()"}) + "\n")
    with pytest.raises(TrainingError, match="no 'prompt_text' column.*column_map"):
        load_traces(path)


def test_writing_a_record_whose_image_is_missing_fails(tmp_path):
    record = TraceRecord("e", "h", "train", 0, "sofa", "p", "r", image_path="images/none.png")
    with pytest.raises(TrainingError, match="none.png is missing"):
        write_traces([record], tmp_path / "traces")


def test_a_missing_trace_folder_names_the_remedy(tmp_path):
    with pytest.raises(TrainingError, match="no trace file"):
        load_traces(tmp_path / "nowhere")


def test_chat_examples_hold_the_prompt_as_user_and_the_response_as_completion(trace_folder):
    examples = to_chat_examples(load_traces(trace_folder))
    assert examples[0]["prompt"] == [{"role": "user", "content": "You are at room 0. Objects: 1 chair, 2 sofa. Find a sofa."}]
    assert examples[0]["completion"] == [{"role": "assistant", "content": "navigate(2)"}]
    with_images = to_chat_examples(load_traces(trace_folder), with_images=True)
    assert with_images[0]["images"][0].size == (16, 16)  # decoded from images/h0_s0.png
    assert with_images[0]["prompt"][0]["content"][0]["type"] == "image"


def _answer(action: str) -> str:
    return f"<HISTORY>h</HISTORY>\n<REASONING>r</REASONING>\n<ACTION>{action}</ACTION>"


def test_action_repeats_multiply_the_named_actions_and_leave_the_rest_once(tmp_path):
    folder = tmp_path / "traces"
    answers = [_answer("navigate(2)"), _answer("find_new_rooms()"), _answer("done()"), "no tags at all"]
    records = [replace(r, response_text=answers[r.step]) for r in make_records(folder, homes=2, steps=4)]
    write_traces(records, folder)
    repeated = repeat_by_action(load_traces(folder), {"navigate": 3, "done": 2})
    counts = {answer: list(repeated["response_text"]).count(answer) for answer in answers}
    assert counts == {answers[0]: 6, answers[1]: 2, answers[2]: 4, answers[3]: 2}  # two homes each


def test_a_checks_yes_repeats_like_an_action_and_a_decision_that_says_yes_does_not(tmp_path):
    folder = tmp_path / "traces"
    answers = ["yes", "no", _answer("done()")]
    records = [replace(r, response_text=answers[r.step], check=r.step < 2)
               for r in make_records(folder, homes=1, steps=3)]
    write_traces(records, folder)
    repeated = repeat_by_action(load_traces(folder), {"yes": 3})
    assert list(repeated["response_text"]) == ["yes", "yes", "yes", "no", answers[2]]


@pytest.mark.parametrize("repeats, message", [({"fly": 2}, "names \\['fly'\\]"), ({"done": 0}, "at least 1"),
                                              ({True: 3}, "quote yes and no in YAML")])
def test_action_repeats_refuse_unknown_actions_and_counts_below_one(trace_folder, repeats, message):
    with pytest.raises(TrainingError, match=message):
        repeat_by_action(load_traces(trace_folder), repeats)
