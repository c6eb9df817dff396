"""Write rosbag2 MCAP bags (zstd chunks) with our message definitions embedded.

Files are written with the mcap library, as rosbag2's MCAP storage plugin lays them out (profile
ros2, schemas in ros2msg encoding, channels in cdr), plus a metadata.yaml of rosbag2 version 9,
so `ros2 bag`, rosbags and the independent mcap_ros2 decoder all read them. Nothing in a bag
depends on the wall clock: the same messages give byte-identical files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer

from localnav_ros.bags.errors import BagError
from localnav_ros.msgs import TYPESTORE, rihs01, serialize

_QOS_RELIABLE = (
    "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n"
    "    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n"
    "  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  avoid_ros_namespace_conventions: false\n"
)


@dataclass
class _Topic:
    channel_id: int
    typename: str
    count: int = 0


@dataclass
class BagWriter:
    """A rosbag2 bag folder holding one MCAP file; use as a context manager.

    Args:
        path: the bag folder to create (must not exist); a path ending in .mcap writes that one
            file alone, without metadata.yaml (`ros2 bag play` and our reader take it as a bag).
        chunk_size: MCAP chunk size in bytes; each chunk is zstd-compressed.
    """

    path: Path
    chunk_size: int = 4 * 1024 * 1024
    _topics: dict[str, _Topic] = field(default_factory=dict, init=False)
    _schemas: dict[str, int] = field(default_factory=dict, init=False)
    _start_ns: int | None = field(default=None, init=False)
    _end_ns: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        if self.path.exists():
            raise BagError(f"{self.path} exists; remove it or choose another output path")
        self._single_file = self.path.suffix == ".mcap"
        if self._single_file:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream = self.path.open("wb")
        else:
            self.path.mkdir(parents=True)
            self._file_name = f"{self.path.name}_0.mcap"
            self._stream = (self.path / self._file_name).open("wb")
        self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="localnav_ros")

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add_topic(self, topic: str, typename: str) -> None:
        """Declare a topic (done on the first write; call it for topics that may stay empty)."""
        if topic in self._topics:
            if self._topics[topic].typename != typename:
                raise BagError(f"topic {topic} already holds {self._topics[topic].typename}, not {typename}")
            return
        if typename not in self._schemas:
            msgdef, _ = TYPESTORE.generate_msgdef(typename, ros_version=2)
            self._schemas[typename] = self._writer.register_schema(typename, "ros2msg", msgdef.encode())
        channel = self._writer.register_channel(
            topic, "cdr", self._schemas[typename], {"offered_qos_profiles": _QOS_RELIABLE}
        )
        self._topics[topic] = _Topic(channel, typename)

    def write(self, topic: str, typename: str, stamp_ns: int, msg: Any) -> None:
        """Serialise and append msg at log time stamp_ns."""
        self.write_raw(topic, typename, stamp_ns, serialize(msg, typename))

    def write_raw(self, topic: str, typename: str, stamp_ns: int, data: bytes) -> None:
        """Append already-serialised CDR bytes at log time stamp_ns."""
        self.add_topic(topic, typename)
        entry = self._topics[topic]
        self._writer.add_message(entry.channel_id, int(stamp_ns), data, int(stamp_ns), entry.count)
        entry.count += 1
        self._start_ns = stamp_ns if self._start_ns is None else min(self._start_ns, stamp_ns)
        self._end_ns = max(self._end_ns, stamp_ns)

    def close(self) -> None:
        """Finish the MCAP file and write metadata.yaml."""
        if self._stream.closed:
            return
        self._writer.finish()
        self._stream.close()
        if self._single_file:
            return
        start = self._start_ns or 0
        info = {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": self._end_ns - start if self._start_ns is not None else 0},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(t.count for t in self._topics.values()),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": name, "type": t.typename, "serialization_format": "cdr",
                        "offered_qos_profiles": _QOS_RELIABLE, "type_description_hash": rihs01(t.typename),
                    },
                    "message_count": t.count,
                }
                for name, t in sorted(self._topics.items())
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self._file_name],
            "files": [
                {
                    "path": self._file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": self._end_ns - start if self._start_ns is not None else 0},
                    "message_count": sum(t.count for t in self._topics.values()),
                }
            ],
            "custom_data": {},
            "ros_distro": "jazzy",
        }
        text = yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False)
        (self.path / "metadata.yaml").write_text(text)
