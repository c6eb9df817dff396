"""Read rosbag2 bags: MCAP and sqlite3, split or single, with or without metadata.yaml.

The storage files are read directly (the mcap library, sqlite3) rather than through rosbags'
AnyReader: on real rosbag2 bags whose metadata.yaml QoS differs from the one stored in the file
(the talker test bags) AnyReader yields nothing, and it cannot parse some embedded definitions
(service events). Messages come out raw; `decode()` uses the project's typestore plus the
definitions embedded in the bag, so a bag of foreign types still reads. A truncated or corrupt
file yields every message before the damage, then raises BagError saying where it stopped.
Messages that cannot be decoded (a serialization format other than CDR, an MCAP channel without
a schema) are still yielded and counted, so `bag info` lists them; their `decode()` refuses.
"""

from __future__ import annotations

import heapq
import logging
import os
import re
import sqlite3
from collections import Counter
from collections.abc import Iterator
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import quote

import yaml
from mcap.reader import NonSeekingReader, make_reader
from rosbags.typesys import get_types_from_idl, get_types_from_msg
from rosbags.typesys.store import Typestore

from localnav_ros.bags.errors import BagError
from localnav_ros.msgs import build_typestore, deserialize

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BagMessage:
    """One recorded message, still serialised.

    typename is the ROS 2 name ('pkg/msg/Name' where an early bag stores 'pkg/Name'), '' on an
    MCAP channel without a schema; encoding is the serialization format the bag declares for the
    topic, and file the storage file it came from (for error messages).
    """

    topic: str
    typename: str
    log_time_ns: int
    data: bytes
    store: Typestore = field(repr=False, compare=False)
    encoding: str
    file: Path = field(repr=False, compare=False)

    def decode(self) -> Any:
        """The message as a rosbags dataclass.

        Raises BagError for a message that holds no CDR to decode or no type to decode it as
        (decoding other bytes as CDR gives garbage or a misleading error), and MsgError if its
        type is unknown or the bytes do not fit it.
        """
        if self.encoding != "cdr":
            raise BagError(
                f"{self.file}: {self.topic} is serialized as {self.encoding!r}, not cdr; only CDR "
                "messages decode (convert the bag to cdr with the tool that wrote it)"
            )
        if not self.typename:
            raise BagError(
                f"{self.file}: {self.topic} has no schema, so its messages have no type to decode as; "
                "record it with its message schema"
            )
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
        present = [path / name for name in _listed_names(metadata) if (path / name).is_file()]
        if present:
            return present
        _log.warning("%s lists no file that exists; reading the folder's storage files", metadata)
    files = sorted(list(path.glob("*.mcap")) + list(path.glob("*.db3")))
    if not files:
        raise BagError(f"{path} holds no .mcap or .db3 storage file")
    return files


def _bag_information(metadata: Path) -> dict:
    """metadata.yaml's rosbag2_bagfile_information mapping.

    A metadata file from another tool, a damaged copy or a hand edit gets a one-line BagError
    naming it, not a traceback from deep inside yaml or a dict lookup.
    """
    try:
        document = yaml.safe_load(metadata.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise BagError(f"{metadata} is not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except yaml.YAMLError as exc:
        raise BagError(f"{metadata} is not valid YAML: {_yaml_problem(exc)}") from exc
    if not isinstance(document, dict):
        kind = "empty" if document is None else f"a {type(document).__name__}"
        raise BagError(f"{metadata} is not a rosbag2 metadata file: its YAML is {kind}, not a mapping")
    info = document.get("rosbag2_bagfile_information")
    if not isinstance(info, dict):
        raise BagError(f"{metadata} is not a rosbag2 metadata file: it has no rosbag2_bagfile_information mapping")
    return info


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """A YAML error on one line (PyYAML's own text quotes the offending line under a caret)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return " ".join(problem.split()) + where


def _listed_names(metadata: Path) -> list[str]:
    """The storage file names metadata.yaml lists: relative_file_paths, else files[].path.

    Every name in either list must stay inside the bag folder: a bag copied from elsewhere must
    not make `bag info` or a replay read files it does not hold ('../x.mcap', '/abs/x.db3').
    """
    info = _bag_information(metadata)
    relative = info.get("relative_file_paths") or []
    entries = info.get("files") or []
    if not isinstance(relative, list) or not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise BagError(f"{metadata}: relative_file_paths and files must be lists (of names, of mappings)")
    paths = [entry.get("path") for entry in entries]
    for name in relative + paths:
        _check_inside_bag(metadata, name)
    return relative or paths


def _check_inside_bag(metadata: Path, name: Any) -> None:
    """BagError unless name is a relative file name that does not climb out of the bag folder."""
    if not isinstance(name, str) or not name:
        raise BagError(f"{metadata} lists {name!r} as a storage file; file names must be non-empty text")
    normal = os.path.normpath(name)
    if os.path.isabs(normal) or normal == os.pardir or normal.startswith(os.pardir + os.sep):
        raise BagError(f"{metadata} lists {name!r}, which is outside the bag folder; refusing to read it")


def _report_empty(path: Path, dropped: Counter[str]) -> None:
    """Log the zero-length messages a storage file held, per topic.

    No CDR message is empty (it starts with a 4-byte encapsulation header), so such a record
    carries nothing to decode: the readers drop it, and this says how many went from where.
    """
    if dropped:
        topics = ", ".join(f"{topic} ({n})" for topic, n in sorted(dropped.items()))
        _log.warning("%s: dropped %d empty messages (zero-length data) on %s", path, dropped.total(), topics)


_SRV_SEPARATOR = re.compile(r"^---[ \t]*\r?$\n?", re.MULTILINE)
_OLD_STYLE_NAME = re.compile(r"^([A-Za-z0-9_]+)/([A-Za-z0-9_]+)$")


def _canonical_typename(name: str) -> str:
    """name as ROS 2 spells message types now: 'pkg/Name' becomes 'pkg/msg/Name'.

    Early rosbag2 bags (rosbag2's own test_bag_for_seek) store the old two-part name; rosbag2
    resolves it to the msg type, and rosbags' parser registers its definition under that name.
    """
    old = _OLD_STYLE_NAME.match(name)
    return f"{old[1]}/msg/{old[2]}" if old else name


def _service_event_definitions(typename: str, text: str) -> dict | None:
    """Types of a service's event message from its embedded .srv text, or None for a message.

    rosbag2 stores the service's request --- response text, in MCAP under the topic's type
    ('pkg/srv/Name_Event'), in sqlite3 under the service's ('pkg/srv/Name'). The Event message
    on the wire wraps one optional request and one optional response (rosidl's service event
    layout); either part may be empty (std_srvs/srv/Trigger's request).
    """
    parts = _SRV_SEPARATOR.split(text, maxsplit=1)
    if "/srv/" not in typename or len(parts) != 2:
        return None
    base = typename.removesuffix("_Event")
    types = {}
    types.update(get_types_from_msg(parts[0], f"{base}_Request"))
    types.update(get_types_from_msg(parts[1], f"{base}_Response"))
    event = (
        "service_msgs/msg/ServiceEventInfo info\n"
        f"{base}_Request[<=1] request\n{base}_Response[<=1] response\n"
    )
    types.update(get_types_from_msg(event, f"{base}_Event"))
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


def _parse_definition(typename: str, encoding: str, text: str) -> dict:
    """The types an embedded definition declares ({} for a definition the bag does not hold).

    An empty ros2msg text is a message without fields (test_msgs/msg/Empty); rosbags gives it the
    one uint8 member rosidl adds, as its 5-byte CDR messages carry. Any other encoding with no
    text is rosbag2's mark for a definition it could not find ('unknown').
    """
    if encoding == "ros2idl":
        return get_types_from_idl(text)
    if encoding != "ros2msg":
        if text:
            raise ValueError(f"definitions in {encoding!r} cannot be parsed, only ros2msg and ros2idl")
        return {}
    events = _service_event_definitions(typename, text)
    return events if events is not None else get_types_from_msg(text, typename)


def _register_definition(store: Typestore, typename: str, encoding: str, text: str) -> None:
    typename = _canonical_typename(typename)
    if typename in store.fielddefs:
        return
    try:
        types = _parse_definition(typename, encoding, text)
        store.register({k: v for k, v in types.items() if k not in store.fielddefs})
    except Exception as exc:  # rosbags' parsers raise several kinds; the type just stays raw-only
        reason = str(exc).splitlines()[0]
        _log.warning("cannot parse the embedded definition of %s (%s); its messages stay raw", typename, reason)


def _warn_undecodable(path: Path, topic: str, typename: str, encoding: str) -> None:
    """Say once per topic why its messages will not decode (they are still read and counted)."""
    if encoding != "cdr":
        _log.warning("%s: %s is serialized as %r, not cdr; its messages will not decode", path, topic, encoding)
    elif not typename:
        _log.warning("%s: %s has no schema; readers that decode skip its messages", path, topic)


def _read_mcap(path: Path, store: Typestore) -> Iterator[BagMessage]:
    with path.open("rb") as stream:
        reader = NonSeekingReader(stream, validate_crcs=True)
        count = 0
        dropped: Counter[str] = Counter()
        seen_schemas: set[int] = set()
        seen_channels: set[int] = set()
        try:
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                typename = _canonical_typename(schema.name) if schema is not None else ""
                if schema is not None and schema.id not in seen_schemas:
                    seen_schemas.add(schema.id)
                    _register_definition(store, schema.name, schema.encoding, schema.data.decode())
                if channel.id not in seen_channels:
                    seen_channels.add(channel.id)
                    _warn_undecodable(path, channel.topic, typename, channel.message_encoding)
                if not message.data:
                    dropped[channel.topic] += 1
                    continue
                count += 1
                yield BagMessage(
                    channel.topic, typename, message.log_time, bytes(message.data), store,
                    channel.message_encoding, path,
                )
        except BagError:
            raise
        except Exception as exc:  # truncation and corruption surface as assorted mcap/zstd errors
            raise BagError(
                f"{path}: stopped after {count} readable messages at byte {stream.tell()}: "
                f"{type(exc).__name__}: {exc}"
            ) from exc
        finally:
            _report_empty(path, dropped)


def _sqlite_uri(path: Path, immutable: bool) -> str:
    """A read-only file: URI of path, the path quoted so '?', '#' or '%' in it stay part of the name.

    Unquoted, 'bag?x#y/talker.db3' opened (and created) the file 'bag' beside the bag folder.
    """
    return f"file:{quote(str(path))}?mode=ro" + ("&immutable=1" if immutable else "")


def _connect_sqlite(path: Path) -> sqlite3.Connection:
    """path opened read-only, creating nothing beside it where it can.

    Even read-only, sqlite creates -wal and -shm files for a WAL-mode file in a writable folder.
    Without a non-empty -wal there is no logged write to recover, so the file is read as it is
    (immutable). A non-empty -wal needs read-only mode and the -shm index it keeps; where that
    cannot be had (a read-only folder) the file is read as it is.
    """
    wal = path.with_name(path.name + "-wal")
    if not (wal.is_file() and wal.stat().st_size):
        return sqlite3.connect(_sqlite_uri(path, immutable=True), uri=True)
    try:
        db = sqlite3.connect(_sqlite_uri(path, immutable=False), uri=True)
        db.execute("SELECT count(*) FROM sqlite_master").fetchone()
        return db
    except sqlite3.Error:
        return sqlite3.connect(_sqlite_uri(path, immutable=True), uri=True)


def _read_sqlite(path: Path, store: Typestore) -> Iterator[BagMessage]:
    count = 0
    dropped: Counter[str] = Counter()
    try:
        with closing(_connect_sqlite(path)) as db:
            tables = {row[0] for row in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            if "message_definitions" in tables:
                for typename, encoding, text in db.execute(
                    "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions"
                ):
                    _register_definition(store, typename, encoding, text)
            rows = db.execute("SELECT id, name, type, serialization_format FROM topics")
            topics = {tid: (name, _canonical_typename(typename), encoding) for tid, name, typename, encoding in rows}
            for name, typename, encoding in topics.values():
                _warn_undecodable(path, name, typename, encoding)
            for topic_id, timestamp, data in db.execute(
                "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id"
            ):
                name, typename, encoding = topics[topic_id]
                if not data:  # an empty blob, or NULL where the table lacks rosbag2's NOT NULL
                    dropped[name] += 1
                    continue
                count += 1
                yield BagMessage(name, typename, int(timestamp), bytes(data), store, encoding, path)
    except (sqlite3.Error, KeyError) as exc:
        raise BagError(f"{path}: stopped after {count} readable messages: {type(exc).__name__}: {exc}") from exc
    finally:
        _report_empty(path, dropped)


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
            with closing(_connect_sqlite(file)) as db:
                rows = db.execute("SELECT name, type FROM topics")
                return {(name, _canonical_typename(typename)) for name, typename in rows}
        with file.open("rb") as stream:
            summary = make_reader(stream).get_summary()
        if summary is None:
            return set()
        schemas = {key: _canonical_typename(schema.name) for key, schema in summary.schemas.items()}
        return {(c.topic, schemas.get(c.schema_id, "")) for c in summary.channels.values()}  # 0: schemaless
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
