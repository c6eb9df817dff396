"""Write rosbag2 bags of version 9 (MCAP storage, zstd chunks) through rosbags' rosbag2 writer.

rosbags lays the files out as rosbag2's MCAP storage plugin does: profile ros2, each type's
schema in ros2msg with its dependent types, channels in cdr with their offered QoS, a 'rosbag2'
metadata record, and a metadata.yaml whose topics carry their QoS as a YAML list and their
RIHS01 type hash: the shape Jazzy's `ros2 bag info` and `ros2 bag play` parse (a hand-written
file that kept version 8's QoS string under version 9 made both fail). The one thing rosbags
leaves out, the chunk CRCs, is filled in on close. Nothing in a bag depends on the wall clock:
the same messages give byte-identical files.
"""

from __future__ import annotations

import os
import shutil
import struct
import tempfile
import zlib
from pathlib import Path
from typing import Any

import zstandard
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Connection, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

from localnav_ros.bags.errors import BagError
from localnav_ros.msgs import serialize, typestore

_INFINITE = QosTime(sec=9223372036, nsec=854775807)
"""RMW_DURATION_INFINITE as rosbag2 records it (no deadline, lifespan or lease)."""


def _offered_qos(depth: int, durability: QosDurability) -> Qos:
    """A reliable keep-last profile, as rclcpp publishers offer by default."""
    return Qos(
        history=QosHistory.KEEP_LAST, depth=depth, reliability=QosReliability.RELIABLE, durability=durability,
        deadline=_INFINITE, lifespan=_INFINITE, liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE, avoid_ros_namespace_conventions=False,
    )


_STREAM_QOS = _offered_qos(10, QosDurability.VOLATILE)
_LATCHED_QOS = _offered_qos(1, QosDurability.TRANSIENT_LOCAL)
_LATCHED_TOPICS = frozenset({"/tf_static"})
"""Topics whose publishers latch (tf2's static broadcaster). `ros2 bag play` publishes with the
recorded QoS, and a volatile /tf_static never reaches a tf listener, which asks for transient local."""


_CRC_OFFSET = 1 + 8 + 3 * 8
"""Where a chunk record's uncompressed_crc starts: after opcode, length, start, end and size."""


def _chunk_crcs(path: Path) -> list[tuple[int, int]]:
    """(file offset of the CRC field, CRC32 of the uncompressed records) of each chunk in path."""
    crcs = []
    with path.open("rb") as stream:
        start = stream.tell()
        for record in StreamReader(stream, emit_chunks=True).records:
            if isinstance(record, Chunk):
                data = zstandard.decompress(record.data, record.uncompressed_size)
                crcs.append((start + _CRC_OFFSET, zlib.crc32(data)))
            start = stream.tell()
    return crcs


def _fill_chunk_crcs(path: Path) -> None:
    """Write each chunk's CRC, which rosbags leaves 0 ('not computed') and rosbag2's libmcap writes.

    With it a reader that validates CRCs stops at a damaged chunk instead of decoding garbage:
    zstd data mostly made of raw literals (JPEG and PNG bytes) still decompresses when damaged.
    """
    crcs = _chunk_crcs(path)
    with path.open("r+b") as stream:
        for offset, crc in crcs:
            stream.seek(offset)
            stream.write(struct.pack("<I", crc))


class BagWriter:
    """A rosbag2 bag folder holding one MCAP file; use as a context manager.

    Args:
        path: the bag folder to create (must not exist); a path ending in .mcap writes that one
            storage file alone, without metadata.yaml (`ros2 bag play` and our reader take it as
            a bag: the file holds its own rosbag2 metadata record).
    """

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} exists; remove it or choose another output path")
        self._staging: Path | None = None
        folder = self.path
        if self.path.suffix == ".mcap":
            # rosbags writes a folder named like its file; build it beside the target, keep the file.
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._staging = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
            folder = self._staging / self.path.stem
        self._writer = Writer(folder, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._storage = self._writer.storage.path  # rosbags names it after the folder
        self._connections: dict[str, Connection] = {}
        self._closed = False

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add_topic(self, topic: str, typename: str) -> None:
        """Declare a topic (done on the first write; call it for topics that may stay empty)."""
        if topic in self._connections:
            if self._connections[topic].msgtype != typename:
                raise BagError(f"topic {topic} already holds {self._connections[topic].msgtype}, not {typename}")
            return
        store = typestore()
        if typename not in store.fielddefs:
            raise BagError(
                f"{self.path}: cannot declare {topic}: unknown message type {typename!r}; "
                "add its .msg file under msg_schemas/"
            )
        qos = _LATCHED_QOS if topic in _LATCHED_TOPICS else _STREAM_QOS
        self._connections[topic] = self._writer.add_connection(
            topic, typename, typestore=store, offered_qos_profiles=[qos]
        )

    def write(self, topic: str, typename: str, log_time_ns: int, msg: Any) -> None:
        """Serialise and append msg at log time log_time_ns."""
        self.write_raw(topic, typename, log_time_ns, serialize(msg, typename))

    def write_raw(self, topic: str, typename: str, log_time_ns: int, data: bytes) -> None:
        """Append already-serialised CDR bytes at log time log_time_ns."""
        self.add_topic(topic, typename)
        self._writer.write(self._connections[topic], int(log_time_ns), data)

    def close(self) -> None:
        """Finish the MCAP file and write metadata.yaml (or move the lone .mcap file into place)."""
        if self._closed:
            return
        self._closed = True
        self._writer.close()
        _fill_chunk_crcs(self._storage)
        if self._staging is not None:
            os.replace(self._storage, self.path)
            shutil.rmtree(self._staging)
