"""Build messages by type name with defaults, and move them to and from bytes.

rosbags' generated classes have no default values, so node code would otherwise spell out every
field. `make` fills what the caller leaves out with ROS's defaults (zeros, empty strings, empty
arrays, nested defaults); node code builds messages the same way under rclpy and in-process,
because the rclpy adapter publishes these objects as serialised bytes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from rosbags.typesys.store import Typestore

from localnav_ros.msgs.errors import MsgError
from localnav_ros.msgs.typestore import typestore

# Nodetype values of rosbags' field definitions.
_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4

_NUMPY_DTYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}


def _default(nodetype: int, detail: Any, store: Typestore) -> Any:
    if nodetype == _BASE:
        name = detail[0]
        if name == "string":
            return ""
        if name == "bool":
            return False
        return 0.0 if name.startswith("float") else 0
    if nodetype == _NAME:
        return make(detail, store=store)
    (subtype, subdetail), length = detail
    if subtype == _BASE and subdetail[0] in _NUMPY_DTYPES:
        return np.zeros(length if nodetype == _ARRAY else 0, dtype=_NUMPY_DTYPES[subdetail[0]])
    if nodetype == _ARRAY:
        return [_default(subtype, subdetail, store) for _ in range(length)]
    return []


def make(typename: str, *, store: Typestore | None = None, **fields: Any) -> Any:
    """A message of typename with the given fields and defaults for the rest.

    Raises MsgError for an unknown type or a field the type does not have.
    """
    store = store or typestore()
    try:
        _, fielddefs = store.fielddefs[typename]
    except KeyError:
        raise MsgError(f"unknown message type {typename!r}") from None
    values = {
        name: fields[name] if name in fields else _default(nodetype, detail, store)
        for name, (nodetype, detail) in fielddefs
    }
    # A key-view comparison rather than building sets: make runs for every message and sub-message.
    if not fields.keys() <= values.keys():
        unknown = sorted(set(fields) - set(values))
        raise MsgError(f"{typename} has no field(s) {unknown}; its fields are {sorted(values)}")
    return store.types[typename](**values)


def msg_type(typename: str, store: Typestore | None = None) -> type:
    """The rosbags class of typename (for isinstance checks and constants)."""
    store = store or typestore()
    try:
        return store.types[typename]
    except KeyError:
        raise MsgError(f"unknown message type {typename!r}") from None


def typename_of(msg: Any) -> str:
    """The ROS type name of a rosbags message ('sensor_msgs/msg/Image')."""
    return msg.__msgtype__


def serialize(msg: Any, typename: str | None = None, store: Typestore | None = None) -> bytes:
    """CDR bytes of a message, as rclpy and rosbag2 store them."""
    store = store or typestore()
    return bytes(store.serialize_cdr(msg, typename or typename_of(msg)))


def deserialize(data: bytes | memoryview, typename: str, store: Typestore | None = None) -> Any:
    """A message from CDR bytes; raises MsgError naming the type when the bytes do not fit."""
    store = store or typestore()
    try:
        return store.deserialize_cdr(data, typename)
    except KeyError:
        raise MsgError(f"unknown message type {typename!r}") from None
    except Exception as exc:  # rosbags raises assorted errors on short or garbled buffers
        raise MsgError(f"{len(data)} bytes do not decode as {typename}: {exc}") from exc
