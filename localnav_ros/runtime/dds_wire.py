"""ROS 2's wire conventions on Cyclone DDS: names, types, QoS, and raw CDR in and out.

A ROS 2 topic `/a/b` of type `pkg/msg/Name` is the DDS topic `rt/a/b` of type
`pkg::msg::dds_::Name_` (what rmw_cyclonedds_cpp creates). The DDS type is generated here from
the project typestore's field definitions, so Cyclone announces the same structure (XTypes type
information) as a C++ node built from the same .msg file, but samples never go through
Cyclone's Python serialiser: a writer hands Cyclone the CDR bytes of rosbags' serializer as they
are, and a reader takes the bytes as they came, for the typestore to deserialise. So the bytes
on the wire are rosbags' CDR, the same bytes the rclpy runtime and a bag hold.

Imports cyclonedds lazily (it is the optional `dds` extra): importing this module needs only
the typestore.
"""

from __future__ import annotations

import functools
from typing import Any

from localnav_ros.msgs import typestore
from localnav_ros.runtime.api import QoS

ROS_TOPIC_PREFIX = "rt"
"""rmw_cyclonedds_cpp's prefix of topic data (rq/rr are service requests and replies)."""
RELIABLE_MAX_BLOCKING_S = 0.1
"""How long a reliable write may block on a full history: ROS 2's default (100 ms)."""

_PRIMITIVES = {
    "bool": "bool", "byte": "uint8", "char": "uint8", "int8": "int8", "uint8": "uint8",
    "int16": "int16", "uint16": "uint16", "int32": "int32", "uint32": "uint32", "int64": "int64",
    "uint64": "uint64", "float32": "float32", "float64": "float64",
}
"""ROS 2 primitive -> the cyclonedds.idl.types name of the same IDL type (byte and char are octets;
bool is Python's bool there)."""


def import_cyclonedds() -> Any:
    """The cyclonedds package, or an ImportError that says how to install it."""
    try:
        import cyclonedds
        import cyclonedds.idl  # noqa: F401 - the submodules used below
    except ImportError as exc:
        raise ImportError("cyclonedds is not installed: pip install 'localnav_ros[dds]' "
                          "(cyclonedds==11.0.1) to use the DDS runtime") from exc
    return cyclonedds


def dds_topic_name(topic: str) -> str:
    """The DDS topic of an absolute ROS topic: '/api/sport/request' -> 'rt/api/sport/request'."""
    if not topic.startswith("/"):
        raise ValueError(f"resolve {topic!r} to an absolute name (resolve_topic) before naming its DDS topic")
    return f"{ROS_TOPIC_PREFIX}{topic}"


def dds_type_name(typename: str) -> str:
    """The DDS type of a ROS type: 'std_msgs/msg/String' -> 'std_msgs::msg::dds_::String_'."""
    package, kind, name = typename.split("/")
    return f"{package}::{kind}::dds_::{name}_"


@functools.cache
def idl_type(typename: str) -> type:
    """The cyclonedds IdlStruct of a ROS message type, built from the typestore's field definitions.

    Raises:
        KeyError: typename is not in the typestore (the error names it).
    """
    cyclonedds = import_cyclonedds()
    from cyclonedds.idl import make_idl_struct

    store = typestore()
    if typename not in store.fielddefs:
        raise KeyError(f"{typename} is not in the project typestore (msg_schemas/ or Jazzy's)")
    _, fields = store.fielddefs[typename]
    members = {name: _field_type(cyclonedds.idl.types, desc) for name, desc in fields}
    if not members:  # an empty ROS message carries one uint8, as rosidl generates it
        members = {"structure_needs_at_least_one_member": cyclonedds.idl.types.uint8}
    return make_idl_struct(typename.replace("/", "_"), dds_type_name(typename), members)


def _field_type(types: Any, desc: tuple) -> Any:
    """The cyclonedds.idl.types annotation of one rosbags field description."""
    kind, detail = desc
    kind = int(kind)
    if kind == 1:  # BASE: (name, string bound)
        name, bound = detail
        if name in ("string", "wstring"):
            return types.bounded_str[bound] if bound else str
        return bool if name == "bool" else getattr(types, _PRIMITIVES[name])
    if kind == 2:  # NAME: a nested message
        return idl_type(detail)
    element, size = detail
    if kind == 3:  # ARRAY: fixed length
        return types.array[_field_type(types, element), size]
    return types.sequence[_field_type(types, element), size] if size else types.sequence[_field_type(types, element)]


def dds_qos(qos: QoS) -> Any:
    """The DDS QoS of a ROS QoS: keep-last depth, reliability, durability (transient local latches)."""
    import_cyclonedds()
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.util import duration

    reliability = (Policy.Reliability.Reliable(duration(seconds=RELIABLE_MAX_BLOCKING_S)) if qos.reliable
                   else Policy.Reliability.BestEffort)
    durability = Policy.Durability.TransientLocal if qos.transient_local else Policy.Durability.Volatile
    return Qos(Policy.History.KeepLast(qos.depth), reliability, durability,
               Policy.DataRepresentation(use_cdrv0_representation=True))


def participant_config(interface: str = "", peers: tuple[str, ...] = (), max_message_size: str = "") -> str:
    """A CYCLONEDDS_URI XML string: the network interface to use (name or address; "" lets
    Cyclone choose), unicast peers (addresses) for networks without multicast, and the largest
    RTPS message (e.g. "65500B"; "" keeps Cyclone's 14720B). Large messages matter for images:
    on loopback a 900 kB frame is 14 datagrams instead of 63, and a lost one costs a repair."""
    general = ""
    if interface:
        attribute = "address" if interface[0].isdigit() else "name"
        general += f'<Interfaces><NetworkInterface {attribute}="{interface}"/></Interfaces>'
    if max_message_size:
        general += f"<MaxMessageSize>{max_message_size}</MaxMessageSize>"
    parts = [f"<General>{general}</General>"] if general else []
    if peers:
        listed = "".join(f'<Peer address="{peer}"/>' for peer in peers)
        parts.append(f"<Discovery><Peers>{listed}</Peers><ParticipantIndex>auto</ParticipantIndex>"
                     "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex></Discovery>")
    return f"<CycloneDDS><Domain>{''.join(parts)}</Domain></CycloneDDS>"


class RawWriter:
    """A DataWriter that writes CDR bytes as they are (they must start with the encapsulation header)."""

    def __init__(self, participant: Any, topic: str, typename: str, qos: QoS) -> None:
        import_cyclonedds()
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        self.topic = Topic(participant, dds_topic_name(topic), idl_type(typename))
        self.writer = DataWriter(participant, self.topic, qos=dds_qos(qos))

    def write(self, cdr: bytes) -> None:
        from cyclonedds._clayer import ddspy_write
        from cyclonedds.core import DDSException

        ret = ddspy_write(self.writer._ref, cdr)
        if ret < 0:
            raise DDSException(ret, f"while writing {len(cdr)} bytes on {self.topic.get_name()}")

    def subscription_count(self) -> int:
        """Readers matched with this writer, in this process or elsewhere on the domain."""
        return len(self.writer.get_matched_subscriptions())


class RawReader:
    """A DataReader that takes samples as the CDR bytes that came over the wire."""

    def __init__(self, participant: Any, topic: str, typename: str, qos: QoS) -> None:
        import_cyclonedds()
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        self.typename = typename
        self.topic = Topic(participant, dds_topic_name(topic), idl_type(typename))
        self.reader = DataReader(participant, self.topic, qos=dds_qos(qos))
        self.condition = ReadCondition(self.reader, SampleState.Any | ViewState.Any | InstanceState.Any)
        self._waitset: Any = None

    def take(self, limit: int = 64) -> list[bytes]:
        """Up to limit waiting samples, oldest first, as bytes (invalid samples, e.g. disposals, skipped)."""
        return [data for data, _ in self.take_stamped(limit)]

    def take_stamped(self, limit: int = 64) -> list[tuple[bytes, int]]:
        """Like take, each sample with its source timestamp (the writer's clock at write, ns)."""
        from cyclonedds._clayer import ddspy_take
        from cyclonedds.core import DDSException, InstanceState, SampleState, ViewState

        ret = ddspy_take(self.reader._ref, SampleState.Any | ViewState.Any | InstanceState.Any, limit)
        if isinstance(ret, int):
            raise DDSException(ret, f"while taking from {self.topic.get_name()}")
        return [(bytes(data), int(info.source_timestamp)) for data, info in ret if info.valid_data]

    def condition_wait(self, timeout_s: float) -> None:
        """Block until a sample is waiting or timeout_s passed."""
        from cyclonedds.core import WaitSet
        from cyclonedds.util import duration

        if self._waitset is None:
            self._waitset = WaitSet(self.reader.participant)
            self._waitset.attach(self.condition)
        self._waitset.wait(duration(seconds=timeout_s))

    def lost(self) -> int:
        """Samples the middleware dropped before this reader took them (sample-lost total)."""
        return int(self.reader.get_sample_lost_status().total_count)
