"""Damaged copies of the real quadruped bag: replay publishes the readable part and says where it stopped.

The bag's MCAP file holds sixteen zstd chunks of about 1 MB (4.2 s of bag time each); the tests
count the messages in each chunk with the mcap library's own record reader, damage a copy in
tmp_path, and replay it through the image republisher and the scene-graph builder.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from mcap.reader import breakup_chunk
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader

from localnav_ros.bags import read_bag
from tests.faults.bag_streams import BAG, GOAL_LABELS, run_graph

BUILDER = ("image_republisher", "scene_graph_builder")
STOP = re.compile(r"stopped after (\d+) readable messages at byte (\d+)")
STORAGE = f"{BAG.name}.mcap"
DAMAGED_CHUNK = 4
"""The chunk that starts at 17.4 s of bag time, by when the builder has seen the chair and the person."""
CUT_CHUNK = 8
"""The chunk that starts at 34.8 s."""


def copy_of_bag(tmp_path: Path) -> Path:
    """The bag folder's metadata and storage file, copied (the expected outputs beside them are not)."""
    bag = tmp_path / BAG.name
    bag.mkdir()
    for name in ("metadata.yaml", STORAGE):
        shutil.copy(BAG / name, bag / name)
    return bag


def chunk_layout(path: Path) -> list[tuple[int, int, int]]:
    """(start byte, end byte, message count) of each chunk, in file order."""
    layout = []
    with path.open("rb") as stream:
        reader = StreamReader(stream, emit_chunks=True)
        start = stream.tell()
        for record in reader.records:
            if isinstance(record, Chunk):
                count = sum(isinstance(r, Message) for r in breakup_chunk(record))
                layout.append((start, stream.tell(), count))
            start = stream.tell()
    return layout


def test_a_corrupted_chunk_replays_the_chunks_before_it_and_names_the_byte_where_it_stopped(tmp_path):
    bag = copy_of_bag(tmp_path)
    storage = bag / STORAGE
    layout = chunk_layout(storage)
    assert len(layout) == 16
    start, end, _ = layout[DAMAGED_CHUNK]
    data = bytearray(storage.read_bytes())
    middle = (start + end) // 2
    data[middle:middle + 32] = bytes(b ^ 0xFF for b in data[middle:middle + 32])
    storage.write_bytes(bytes(data))

    run = run_graph(read_bag(bag), nodes=BUILDER)
    stop = STOP.search(run.result.stopped_early)
    assert stop, run.result.stopped_early
    readable = sum(count for _, _, count in layout[:DAMAGED_CHUNK])
    assert run.result.published == int(stop.group(1)) == readable
    assert start < int(stop.group(2)) <= end, "the byte named lies in the damaged chunk"
    assert storage.name in run.result.stopped_early
    assert run.callback_errors() == {}
    assert GOAL_LABELS <= run.labels(), "the 17 s before the damage already show the chair and the person"


def test_a_truncated_bag_replays_every_whole_chunk_and_names_the_byte_where_it_stopped(tmp_path):
    bag = copy_of_bag(tmp_path)
    storage = bag / STORAGE
    layout = chunk_layout(storage)
    data = storage.read_bytes()
    cut = (layout[CUT_CHUNK][0] + layout[CUT_CHUNK][1]) // 2
    storage.write_bytes(data[:cut])

    run = run_graph(read_bag(bag), nodes=BUILDER)
    stop = STOP.search(run.result.stopped_early)
    assert stop, run.result.stopped_early
    assert run.result.published == int(stop.group(1)) == sum(count for _, _, count in layout[:CUT_CHUNK])
    assert int(stop.group(2)) <= cut
    assert run.callback_errors() == {}
    assert run.builder.builder.frame_counts["integrated"] > 0 and GOAL_LABELS <= run.labels()
