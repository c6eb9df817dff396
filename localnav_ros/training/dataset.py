"""The trace dataset: teacher decisions as (set-of-marks image, prompt, response) records.

Format (one folder; `datasets` reads it with `load_dataset("json", data_files=...)`):

    traces/
      traces.jsonl      one JSON object per decision, fields below
      images/           set-of-marks PNGs, named by image_path / panorama_path (relative to the folder)
      manifest.json     optional: how the traces were made (backend, seeds, revision; see traces)

Fields of a record (`TraceRecord`):
    episode_id (str), home_id (str), split ("train" | "val" | "test": the simulator split
    the home came from), step (int, decision index within the episode), goal (str),
    prompt_text (str), response_text (str), image_path (str, relative, "" if none),
    valid_object_ids (list[int]), valid_room_ids (list[int]),
    outcome ("success" | "failure": the episode's result; "relabelled": a state the student
    visited, answered by the teacher (DAgger, training.dagger), whatever the episode's result;
    "counterfactual": a target check about another object than the one checked, answered by the
    teacher (training.check_negatives); SFT keeps successes, relabelled and counterfactual records),
    panorama_path (str, relative, "" if the prompt had no look-around panorama),
    check (bool: a target check's question, answered yes or no, not a decision),
    request_id (str: the navigator's id of the request, "" in traces made before it was kept).

prompt_text is the composer's Prompt.text unchanged: every backend sends it as the one user
turn (decider.chat.build_messages), so SFT formats it with the model's own chat template
exactly as llama.cpp does at deployment (see to_chat_examples).

Train and validation are split by home, never by step: every decision of a home goes to one
side, so validation measures generalisation to unseen homes, as the paper's held-out homes
do. A public objectnav SFT set (image/prompt/response columns under other names) loads
through a column mapping; its missing fields get neutral values (one "home" per row when it
has no home column, so the split still never cuts a group).
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from localnav_ros.decider.parser import parse_answer, parse_check
from localnav_ros.training.errors import TrainingError
from localnav_ros.vocab import ACTIONS, CHECK_ANSWERS

__all__ = [
    "TRACES_FILE",
    "TraceRecord",
    "load_traces",
    "repeat_by_action",
    "split_by_home",
    "to_chat_examples",
    "write_traces",
]

logger = logging.getLogger(__name__)

TRACES_FILE = "traces.jsonl"
IMAGES_DIR = "images"
REQUIRED_FIELDS = ("prompt_text", "response_text")
OUTCOMES = ("success", "failure", "relabelled", "counterfactual")
TRAINED_OUTCOMES = ("success", "relabelled", "counterfactual")  # what load_traces keeps by default


@dataclass(frozen=True)
class TraceRecord:
    """One decision of a teacher episode (see the module docstring for the field meanings)."""

    episode_id: str
    home_id: str
    split: str
    step: int
    goal: str
    prompt_text: str
    response_text: str
    image_path: str = ""
    valid_object_ids: list[int] = field(default_factory=list)
    valid_room_ids: list[int] = field(default_factory=list)
    outcome: str = "success"
    panorama_path: str = ""
    check: bool = False
    request_id: str = ""


DEFAULTS: dict[str, Any] = {
    "episode_id": "",
    "home_id": "",
    "split": "train",
    "step": 0,
    "goal": "",
    "image_path": "",
    "valid_object_ids": [],
    "valid_room_ids": [],
    "outcome": "success",
    "panorama_path": "",
    "check": False,
    "request_id": "",
}


def write_traces(records: Iterable[TraceRecord], folder: str | Path) -> Path:
    """Write records as folder/traces.jsonl (images must already lie under folder/images).

    Raises:
        TrainingError: for a record whose outcome is unknown or whose image is missing.
    """
    folder = Path(folder)
    (folder / IMAGES_DIR).mkdir(parents=True, exist_ok=True)
    path = folder / TRACES_FILE
    count = 0
    with path.open("w", encoding="utf-8") as stream:
        for record in records:
            if record.outcome not in OUTCOMES:
                raise TrainingError(
                    f"record {record.episode_id}/{record.step}: outcome {record.outcome!r} not in {OUTCOMES}",
                )
            for image in (record.image_path, record.panorama_path):
                if image and not (folder / image).is_file():
                    raise TrainingError(
                        f"record {record.episode_id}/{record.step}: image {folder / image} is missing; "
                        f"write the set-of-marks PNG under {folder / IMAGES_DIR} first"
                    )
            stream.write(json.dumps(asdict(record), sort_keys=True) + "\n")
            count += 1
    logger.info("wrote %d trace records to %s", count, path)
    return path


def load_traces(
    source: str | Path,
    column_map: Mapping[str, str] | None = None,
    successful_only: bool = True,
) -> Any:
    """Load a trace folder (or a JSONL file of a public SFT set) as a `datasets.Dataset`.

    Args:
        source: A trace folder (holding traces.jsonl) or a .jsonl / .json file.
        column_map: Source column name -> our field name, e.g. {"question": "prompt_text",
            "answer": "response_text", "image": "image_path", "scene": "home_id"}.
        successful_only: Drop records of failed episodes (the paper trains on successes); relabelled
            records stay, their answers being the teacher's.

    Returns:
        A Dataset with every TraceRecord field; image_path made absolute ("" stays "").

    Raises:
        TrainingError: for a missing file or a record without prompt or response.
    """
    from datasets import load_dataset

    source = Path(source)
    path = source / TRACES_FILE if source.is_dir() else source
    if not path.is_file():
        raise TrainingError(f"no trace file at {path}; build one with `localnav train traces` or write_traces()")
    dataset = load_dataset("json", data_files=str(path), split="train")
    if column_map:
        missing = sorted(set(column_map) - set(dataset.column_names))
        if missing:
            raise TrainingError(f"column_map names columns {missing} that {path} lacks (it has {dataset.column_names})")
        dataset = dataset.rename_columns(dict(column_map))
    for name in REQUIRED_FIELDS:
        if name not in dataset.column_names:
            raise TrainingError(
                f"{path} has no {name!r} column (columns: {dataset.column_names}); "
                f"pass column_map={{'<its name>': {name!r}}}"
            )
    base_dir = path.parent
    keep = [f for f in TraceRecord.__dataclass_fields__]

    def normalise(row: dict[str, Any], index: int) -> dict[str, Any]:
        out = {name: row.get(name) for name in keep}
        for name, default in DEFAULTS.items():
            if out[name] is None or out[name] == "":
                out[name] = default
        if not out["home_id"]:
            out["home_id"] = f"row-{index}"
        if not out["episode_id"]:
            out["episode_id"] = out["home_id"]
        if not row.get("prompt_text") or not row.get("response_text"):
            raise TrainingError(f"{path} row {index} has an empty prompt_text or response_text")
        for name in ("image_path", "panorama_path"):
            image = str(out[name])
            out[name] = str((base_dir / image).resolve()) if image else ""
        out["step"] = int(out["step"])
        out["valid_object_ids"] = [int(v) for v in out["valid_object_ids"]]
        out["valid_room_ids"] = [int(v) for v in out["valid_room_ids"]]
        return out

    dataset = dataset.map(normalise, with_indices=True, remove_columns=dataset.column_names)
    if successful_only:
        dataset = dataset.filter(lambda row: row["outcome"] in TRAINED_OUTCOMES)
    logger.info("loaded %d trace records from %s", len(dataset), path)
    return dataset


def home_goes_to_validation(home_id: str, validation_fraction: float, seed: int) -> bool:
    """Whether a home is held out: a hash of (seed, home), so the split needs no global state."""
    digest = hashlib.sha256(f"{seed}:{home_id}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2**64 < validation_fraction


def split_by_home(dataset: Any, validation_fraction: float = 0.1, seed: int = 0) -> Any:
    """Split into DatasetDict(train, validation) by home: no home appears on both sides.

    At least one home goes to each side when there are two or more homes, so a small set
    still has a validation split.

    Raises:
        TrainingError: for a fraction outside (0, 1) or fewer than two homes.
    """
    from datasets import DatasetDict

    if not 0.0 < validation_fraction < 1.0:
        raise TrainingError(f"validation_fraction {validation_fraction} must lie in (0, 1)")
    homes = sorted(set(dataset["home_id"]))
    if len(homes) < 2:
        raise TrainingError(f"cannot split by home: only {homes} present; collect traces in at least two homes")
    held_out = {h for h in homes if home_goes_to_validation(h, validation_fraction, seed)}
    if not held_out:
        held_out = {min(homes, key=lambda h: hashlib.sha256(f"{seed}:{h}".encode()).digest())}
    if held_out == set(homes):
        held_out.discard(max(homes, key=lambda h: hashlib.sha256(f"{seed}:{h}".encode()).digest()))
    train = dataset.filter(lambda row: row["home_id"] not in held_out)
    validation = dataset.filter(lambda row: row["home_id"] in held_out)
    logger.info("split %d homes: %d train, %d validation", len(homes), len(homes) - len(held_out), len(held_out))
    return DatasetDict(train=train, validation=validation)


def repeat_by_action(dataset: Any, repeats: Mapping[str, int]) -> Any:
    """The records, each one whose answer's action (a target check's yes or no) has a count k in
    `repeats` present k times.

    Why: the teacher's action mix is skewed (find_new_rooms() the commonest, navigate() and
    done() the rarest), and a small student learns that mix long before it reads the prompt,
    while navigate() to a listed goal and done() beside it are what ObjectNav success needs.
    Repeating the rare actions reweights the loss without new traces; so does repeating the yes
    of target checks, which counterfactual checks outnumber. Apply it to the training split
    only, so validation keeps the mix the agent meets. Answers that do not parse appear once.

    Raises:
        TrainingError: for an action the decider does not have, or a count below 1.
    """
    unknown = sorted(set(repeats) - set(ACTIONS) - set(CHECK_ANSWERS), key=str)
    if unknown:
        hint = "; quote yes and no in YAML, which reads them as true and false" if any(
            isinstance(key, bool) for key in unknown) else ""
        raise TrainingError(f"action_repeats names {unknown}; the actions are {[*ACTIONS, *CHECK_ANSWERS]}{hint}")
    low = {action: count for action, count in repeats.items() if int(count) < 1}
    if low:
        raise TrainingError(f"action_repeats counts must be at least 1, got {low}")
    indices: list[int] = []
    for index, row in enumerate(dataset):
        answer = (parse_check(row["response_text"]) if row["check"] else
                  parse_answer(row["response_text"], row["valid_object_ids"], row["valid_room_ids"]))
        indices.extend([index] * (int(repeats.get(answer.action, 1)) if answer.valid else 1))
    logger.info("action_repeats %s: %d records become %d", dict(repeats), len(dataset), len(indices))
    return dataset.select(indices)


def to_chat_examples(dataset: Any, with_images: bool = False) -> Any:
    """Records as TRL's conversational prompt-completion rows (loss falls on the completion).

    The rows mirror what the decider backends send (decider.chat.build_messages): one
    user turn, no system turn of our own, so the tokenizer's chat template adds whatever
    default the model's template adds, as llama.cpp's formatter does with the same template.
    With images, the user turn holds the images first (set-of-marks frame, then the panorama
    when there was one), then the text, and the row an "images" list decoded to PIL images
    (a datasets Image feature), the form TRL's SFTTrainer feeds to a processor.
    """
    from datasets import Image, Sequence

    def convert(row: dict[str, Any]) -> dict[str, Any]:
        images = [path for path in (row["image_path"], row["panorama_path"]) if path]
        if with_images:
            if not images:
                raise TrainingError(f"record {row['episode_id']}/{row['step']} has no image but vision training is on")
            content: Any = [{"type": "image"} for _ in images] + [{"type": "text", "text": row["prompt_text"]}]
        else:
            content = row["prompt_text"]
        out: dict[str, Any] = {
            "prompt": [{"role": "user", "content": content}],
            "completion": [{"role": "assistant", "content": row["response_text"]}],
        }
        if with_images:
            out["images"] = images
        return out

    examples = dataset.map(convert, remove_columns=dataset.column_names)
    return examples.cast_column("images", Sequence(Image())) if with_images else examples
