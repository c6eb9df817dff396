"""Read rosbag2 bags: MCAP and sqlite3, split or single, with or without metadata.yaml.

The storage files are read directly (the mcap library, sqlite3) rather than through rosbags'
AnyReader: on real rosbag2 bags whose metadata.yaml QoS differs from the one stored in the file
(the talker test bags) AnyReader yields nothing, and it cannot parse some embedded definitions
(service events). Messages come out raw; `decode()` uses the project's typestore plus the
definitions embedded in the bag, so a bag of foreign types still reads. A truncated or corrupt
file yields every message before the damage, then raises BagError saying where it stopped.
"""

from __future__ import annotations

import heapq
import logging
import sqlite3
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.reader import NonSeekingReader, make_reader
from rosbags.typesys import get_types_from_idl, get_types_from_msg
from rosbags.typesys.store import Typestore

from localnav_ros.bags.errors import BagError
from localnav_ros.msgs import build_typestore, deserialize

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BagMessage:
    """One recorded message, still serialised (CDR)."""

    topic: str
    typename: str
    log_time_ns: int
    data: bytes
    store: Typestore = field(repr=False, compare=False)

    def decode(self) -> Any:
        """The message as a rosbags dataclass; raises MsgError if its type cannot be decoded."""
        return deserialize(self.data, self.typename, self.store)


@dataclass(frozen=True)
class TopicInfo:
    """A topic as the bag declares it."""

    name: str
    typename: str
    message_count: int


def storage_files(path: Path) -> list[Path]:
    """The storage files of a bag folder (in metadata.yaml order) or a single storage file."""
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise BagError(f"no bag at {path}")
    metadata = path / "metadata.yaml"
    if metadata.is_file():
        try:
            info = yaml.safe_load(metadata.read_text())["rosbag2_bagfile_information"]
            files = [path / name for name in info.get("relative_file_paths", [])]
        except (yaml.YAMLError, KeyError, TypeError) as exc:
            raise BagError(f"{metadata} is not a rosbag2 metadata file: {exc}") from exc
        present = [f for f in files if f.is_file()]
        if present:
            return present
        _log.warning("%s lists no file that exists; reading the folder's storage files", metadata)
    files = sorted(list(path.glob("*.mcap")) + list(path.glob("*.db3")))
    if not files:
        raise BagError(f"{path} holds no .mcap or .db3 storage file")
    return files


def _service_event_definitions(typename: str, text: str) -> dict:
    """Types of a service-event topic ('pkg/srv/Name_Event') from the embedded .srv text.

    rosbag2 stores the service's request --- response text; the Event message that goes on the
    wire wraps one optional request and one optional response (rosidl's service event layout).
    """
    base = typename.removesuffix("_Event")
    request, _, response = text.partition("\n---\n")
    types = {}
    types.update(get_types_from_msg(request, f"{base}_Request"))
    types.update(get_types_from_msg(response, f"{base}_Response"))
    event = (
        "service_msgs/msg/ServiceEventInfo info\n"
        f"{base}_Request[<=1] request\n{base}_Response[<=1] response\n"
    )
    types.update(get_types_from_msg(event, typename))
    # rosbags' msg parser files 'pkg/srv/X' under 'pkg/srv/msg/X'; put the names back.
    return {_srv_name(name): _rename_refs(fields) for name, fields in types.items()}


def _srv_name(name: str) -> str:
    return name.replace("/srv/msg/", "/srv/")


def _rename_refs(value: Any) -> Any:
    if isinstance(value, str):
        return _srv_name(value)
    if isinstance(value, (list, tuple)):
        return type(value)(_rename_refs(v) for v in value)
    return value


def _register_definition(store: Typestore, typename: str, encoding: str, text: str) -> None:
    if not text or typename in store.fielddefs:
        return
    try:
        if encoding == "ros2idl":
            types = get_types_from_idl(text)
        elif "/srv/" in typename and typename.endswith("_Event") and "\n---\n" in text:
            types = _service_event_definitions(typename, text)
        else:
            types = get_types_from_msg(text, typename)
        store.register({k: v for k, v in types.items() if k not in store.fielddefs})
    except Exception as exc:  # rosbags' parsers raise several kinds; the type just stays raw-only
        reason = str(exc).splitlines()[0]
        _log.warning("cannot parse the embedded definition of %s (%s); its messages stay raw", typename, reason)


def _read_mcap(path: Path, store: Typestore) -> Iterator[BagMessage]:
    with path.open("rb") as stream:
        reader = NonSeekingReader(stream, validate_crcs=True)
        count = 0
        seen_schemas: set[int] = set()
        try:
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if schema is None:
                    raise BagError(f"{path}: channel {channel.topic} has no schema")
                if schema.id not in seen_schemas:
                    seen_schemas.add(schema.id)
                    _register_definition(store, schema.name, schema.encoding, schema.data.decode())
                count += 1
                yield BagMessage(channel.topic, schema.name, message.log_time, bytes(message.data), store)
        except BagError:
            raise
        except Exception as exc:  # truncation and corruption surface as assorted mcap/zstd errors
            raise BagError(
                f"{path}: stopped after {count} readable messages at byte {stream.tell()}: "
                f"{type(exc).__name__}: {exc}"
            ) from exc


def _connect_sqlite(path: Path) -> sqlite3.Connection:
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        db.execute("SELECT count(*) FROM sqlite_master").fetchone()
        return db
    except sqlite3.Error:
        # A read-only folder cannot hold the -shm file WAL mode wants; read the file as it is.
        return sqlite3.connect(f"file:{path}?mode=ro&immutable=1", uri=True)


def _read_sqlite(path: Path, store: Typestore) -> Iterator[BagMessage]:
    count = 0
    try:
        db = _connect_sqlite(path)
        tables = {row[0] for row in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if "message_definitions" in tables:
            for typename, encoding, text in db.execute(
                "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions"
            ):
                _register_definition(store, typename, encoding, text)
        topics = {tid: (name, typename) for tid, name, typename in db.execute("SELECT id, name, type FROM topics")}
        for topic_id, timestamp, data in db.execute(
            "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id"
        ):
            name, typename = topics[topic_id]
            count += 1
            yield BagMessage(name, typename, int(timestamp), bytes(data), store)
    except (sqlite3.Error, KeyError) as exc:
        raise BagError(f"{path}: stopped after {count} readable messages: {type(exc).__name__}: {exc}") from exc


REORDER_WINDOW = 512
"""Messages held back to sort a storage file's slightly out-of-order log times."""


def _in_time_order(messages: Iterator[BagMessage], window: int = REORDER_WINDOW) -> Iterator[BagMessage]:
    """messages sorted by log time within a sliding window; on an error, flush, then re-raise."""
    held: list[tuple[int, int, BagMessage]] = []
    order = 0
    try:
        for message in messages:
            heapq.heappush(held, (message.log_time_ns, order, message))
            order += 1
            if len(held) > window:
                yield heapq.heappop(held)[2]
    except BagError:
        while held:
            yield heapq.heappop(held)[2]
        raise
    while held:
        yield heapq.heappop(held)[2]


def read_bag(path: Path | str, topics: set[str] | None = None) -> Iterator[BagMessage]:
    """Every message of a bag in log-time order (split files merged), optionally only some topics."""
    store = build_typestore()
    readers = []
    for file in storage_files(Path(path)):
        if file.suffix == ".mcap":
            readers.append(_in_time_order(_read_mcap(file, store)))
        elif file.suffix == ".db3":
            readers.append(_read_sqlite(file, store))
        else:
            raise BagError(f"{file}: unknown storage format (expected .mcap or .db3)")
    for message in heapq.merge(*readers, key=lambda m: m.log_time_ns):
        if topics is None or message.topic in topics:
            yield message


@dataclass(frozen=True)
class BagSummary:
    """What `localnav bag info` prints."""

    path: Path
    files: list[Path]
    size_bytes: int
    message_count: int
    start_ns: int
    end_ns: int
    topics: list[TopicInfo]

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / 1e9 if self.message_count else 0.0


def declared_topics(file: Path) -> set[tuple[str, str]]:
    """(topic, type) pairs a storage file declares, including topics without messages."""
    try:
        if file.suffix == ".db3":
            return set(_connect_sqlite(file).execute("SELECT name, type FROM topics").fetchall())
        with file.open("rb") as stream:
            summary = make_reader(stream).get_summary()
        if summary is None:
            return set()
        return {(c.topic, summary.schemas[c.schema_id].name) for c in summary.channels.values()}
    except Exception:  # a damaged file declares nothing reliably; its messages still count
        return set()


def summarize(path: Path | str) -> BagSummary:
    """Count every topic's messages by reading the whole bag (metadata.yaml may be wrong or absent)."""
    path = Path(path)
    files = storage_files(path)
    counts: dict[tuple[str, str], int] = {key: 0 for f in files for key in declared_topics(f)}
    start, end, total = 0, 0, 0
    for message in read_bag(path):
        key = (message.topic, message.typename)
        counts[key] = counts.get(key, 0) + 1
        start = message.log_time_ns if total == 0 else min(start, message.log_time_ns)
        end = max(end, message.log_time_ns)
        total += 1
    topics = [TopicInfo(name, typename, n) for (name, typename), n in sorted(counts.items())]
    size = sum(f.stat().st_size for f in files)
    return BagSummary(path, files, size, total, start, end, topics)
