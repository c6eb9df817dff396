"""The one typestore: ROS 2 Jazzy's standard types plus the project's .msg files.

The .msg files under msg_schemas/ are the only definition of our messages: rosidl builds them in
the Docker image, and this module registers the same text with rosbags, so a message serialised
here is byte-compatible with one from rclpy.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from localnav_ros.msgs.errors import MsgError
from localnav_ros.paths import SCHEMA_ROOT


def schema_files(root: Path = SCHEMA_ROOT) -> dict[str, str]:
    """Message definitions under root as {'pkg/msg/Name': text}."""
    if not root.is_dir():
        raise MsgError(f"message schema folder {root} is missing; run from a project checkout")
    return {
        f"{path.parents[1].name}/msg/{path.stem}": path.read_text()
        for path in sorted(root.glob("*/msg/*.msg"))
    }


def build_typestore(root: Path = SCHEMA_ROOT) -> Typestore:
    """A fresh Jazzy typestore with every .msg file under root registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for name, text in schema_files(root).items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


@cache
def typestore() -> Typestore:
    """The process-wide typestore, built on first use (so importing reads no file); register a
    bag's own types on a copy, never here."""
    return build_typestore()


def rihs01(typename: str, store: Typestore | None = None) -> str:
    """The RIHS01 type hash ROS 2 Jazzy puts into type descriptions and bags."""
    store = store or typestore()
    if typename not in store.fielddefs:
        raise MsgError(f"unknown message type {typename!r}; is its .msg file in msg_schemas/?")
    return store.hash_rihs01(typename)
