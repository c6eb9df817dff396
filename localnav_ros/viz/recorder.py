"""A rerun recorder that taps the graph's topics: an .rrd file and/or live viewers, on the bag/sim timeline.

Every entity is logged at its message's header stamp on the `ros_time` timeline, so a
recording of a replayed bag lines up with the bag and a simulator run with sim time. The
recorder owns its RecordingStream (never rerun's global one), so two runs in one process do not
mix. A message the recorder cannot show is logged and counted, never raised into the graph.
Every sink gets the viewer layout of viz.blueprint; a viewer on another machine (the operator's
laptop) is reached over gRPC at the address given as `connect`.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import rerun as rr

from localnav_ros.msgs import MsgError, stamp_to_ns
from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.spark_io import from_dsg_bytes
from localnav_ros.viz import entities
from localnav_ros.viz.blueprint import blueprint
from localnav_ros.viz.errors import VizError
from localnav_ros.vocab import LabelSpace

_log = logging.getLogger(__name__)

TIMELINE = "ros_time"
MIN_TRAJECTORY_STEP_M = 0.05
"""Odometry closer than this to the last trajectory point is not appended (30 Hz odometry at rest)."""
CAMERA_KINDS = ("rgb", "depth", "semantics")
"""Streams thinned to min_image_period_s: at 15 Hz a raw depth stream alone is 14 MB/s."""
VIEWER_PORT = 9876
"""The port a rerun viewer listens on for gRPC unless started with another."""
VIEWER_SCHEMES = ("rerun", "rerun+http", "rerun+https")


def viewer_url(address: str) -> str:
    """The gRPC URL of a rerun viewer: HOST or HOST:PORT (port VIEWER_PORT by default) become
    rerun+http://HOST:PORT/proxy; a URL of one of VIEWER_SCHEMES ending in /proxy is kept.

    Raises:
        VizError: for anything else (another scheme, a non-numeric port, no host).
    """
    if "://" in address:
        if address.split("://", 1)[0] in VIEWER_SCHEMES and address.endswith("/proxy"):
            return address
    else:
        host, _, port = address.partition(":")
        if host and (port.isdigit() or not port):
            return f"rerun+http://{host}:{port or VIEWER_PORT}/proxy"
    raise VizError(f"rerun viewer address {address!r} is neither HOST[:PORT] (e.g. 192.168.1.20:{VIEWER_PORT}) nor a "
                   f"rerun+http://HOST:PORT/proxy URL (schemes {', '.join(VIEWER_SCHEMES)})")


@dataclass(frozen=True)
class RecorderTopics:
    """The topics the recorder taps (absolute names, the graph's defaults); "" leaves one out."""

    rgb: str = "/zed/zed_node/rgb/color/rect/image"
    depth: str = "/zed/zed_node/depth/depth_registered"
    semantics: str = "/localnav/semantics"
    odom: str = "/zed/zed_node/odom"
    dsg: str = "/localnav/dsg"
    prompt: str = "/localnav/prompt"
    decision: str = "/localnav/decision"
    point_goal: str = "/localnav/point_goal"
    pose_command: str = "/localnav/pose_command"
    cmd_vel: str = "/cmd_vel"


class TopicTap(Protocol):
    """What the recorder needs from a runtime: InProcessRuntime.subscribe."""

    def subscribe(self, topic: str, callback: Callable[[Any], None]) -> None: ...


class RerunRecorder:
    """Turns graph messages into rerun entities on one RecordingStream.

    Args:
        stream: where entities go (a file sink, a viewer, memory).
        labelspace: names for the label ids in /localnav/dsg (None: the names the graph carries).
        min_image_period_s: camera frames (rgb, depth, semantics) closer than this, by stamp, to
            the last one logged of their kind are skipped (0 logs every frame).
        viewer: the URL of a remote viewer among the sinks, if any: one that cannot be reached
            when the recording closes costs a warning, not the run that made the recording.
    """

    def __init__(self, stream: rr.RecordingStream, labelspace: LabelSpace | None = None,
                 min_image_period_s: float = 0.5, viewer: str | None = None) -> None:
        self.stream = stream
        self.viewer = viewer
        self.labelspace = labelspace
        self.min_image_period_ns = int(min_image_period_s * 1e9)
        self.counts: Counter[str] = Counter()
        self.skipped: Counter[str] = Counter()
        self.errors: Counter[str] = Counter()
        self._last_image_ns: dict[str, int] = {}
        self._trajectory_m: list[tuple[float, float, float]] = []
        self.stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._handlers: dict[str, Callable[[Any], list[entities.Entity]]] = {
            "rgb": entities.rgb_entities,
            "depth": entities.depth_entities,
            "semantics": entities.semantics_entities,
            "odom": self._odom,
            "dsg": self._dsg,
            "prompt": entities.prompt_entities,
            "decision": entities.decision_entities,
            "point_goal": lambda msg: entities.pose_goal_entities(msg.pose, "world/point_goal", "point goal"),
            "pose_command": entities.pose_command_entities,
            "cmd_vel": entities.cmd_vel_entities,
        }

    def handle(self, kind: str, msg: Any) -> None:
        """Log msg (a message of `kind`, see RecorderTopics) at its header stamp."""
        stamp_ns = stamp_to_ns(msg.header.stamp)
        if kind in CAMERA_KINDS:
            last_ns = self._last_image_ns.get(kind)
            if last_ns is not None and 0 <= stamp_ns - last_ns < self.min_image_period_ns:
                self.skipped[kind] += 1
                return
            self._last_image_ns[kind] = stamp_ns
        try:
            logged = self._handlers[kind](msg)
        except (MsgError, SceneGraphError, ValueError) as exc:
            self.errors[kind] += 1
            _log.warning("rerun: %s message not shown (%d so far): %s", kind, self.errors[kind], exc)
            return
        self.stream.set_time(TIMELINE, timestamp=np.datetime64(stamp_ns, "ns"))
        for path, archetype in logged:
            self.stream.log(path, archetype)
        self.counts[kind] += 1

    def _odom(self, msg: Any) -> list[entities.Entity]:
        p = msg.pose.pose.position
        here = (float(p.x), float(p.y), float(p.z))
        if self._trajectory_m and np.linalg.norm(np.subtract(here, self._trajectory_m[-1])) < MIN_TRAJECTORY_STEP_M:
            return []
        self._trajectory_m.append(here)
        return entities.trajectory_entities(self._trajectory_m)

    def _dsg(self, msg: Any) -> list[entities.Entity]:
        graph = from_dsg_bytes(bytes(np.asarray(msg.layer_contents, dtype=np.uint8)), self.labelspace)
        return entities.scene_graph_entities(graph)

    def close(self) -> None:
        """Flush everything to the sinks and end the recording."""
        try:
            self.stream.flush()
        except RuntimeError as exc:  # rerun's gRPC sink gave up connecting; the other sinks are flushed
            if self.viewer is None:
                raise
            _log.warning("rerun: the viewer at %s missed the end of the recording: %s", self.viewer, exc)
        self.stream.disconnect()


def attach_rerun(
    runtime: TopicTap,
    path: Path | str | None,
    topics: RecorderTopics | Mapping[str, str] | None = None,
    labelspace: LabelSpace | None = None,
    spawn_viewer: bool = False,
    application_id: str = "localnav",
    min_image_period_s: float = 0.5,
    connect: str | None = None,
) -> RerunRecorder:
    """A recorder subscribed to the graph's topics through runtime.subscribe, writing path (.rrd)
    and streaming to the viewers asked for, each sink with the layout of viz.blueprint.

    Args:
        runtime: an InProcessRuntime (or anything with subscribe(topic, callback)).
        path: the .rrd file to write; None streams to the viewers only.
        topics: RecorderTopics, or a mapping of its field names to topic names (overrides).
        labelspace: names for the label ids in /localnav/dsg.
        spawn_viewer: also start a rerun viewer on this machine and stream to it live.
        application_id: the recording's application id in the viewer.
        min_image_period_s: camera frames closer than this (by stamp) are not logged; 0 logs all.
        connect: also stream live to the rerun viewer at this address (see viewer_url), e.g.
            the operator's laptop running `rerun`.

    Raises:
        VizError: for an unknown topic kind, a malformed viewer address, or no sink at all.
    """
    if isinstance(topics, Mapping):
        known = set(asdict(RecorderTopics()))
        unknown = sorted(set(topics) - known)
        if unknown:
            raise VizError(f"unknown recorder topic kinds {unknown}; known: {sorted(known)}")
        topics = RecorderTopics(**topics)
    topics = topics or RecorderTopics()
    if path is None and not spawn_viewer and connect is None:
        raise VizError("attach_rerun needs a path for the .rrd file, spawn_viewer=True or a viewer address to "
                       "connect to")
    url = viewer_url(connect) if connect is not None else None
    stream = rr.RecordingStream(application_id)
    sinks: list[Any] = []
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        sinks.append(rr.FileSink(str(path)))
    if spawn_viewer:
        stream.spawn(connect=False)
        sinks.append(rr.GrpcSink())
    if url is not None:
        _log.info("rerun: streaming to the viewer at %s", url)
        sinks.append(rr.GrpcSink(url))
    stream.set_sinks(*sinks, default_blueprint=blueprint())
    recorder = RerunRecorder(stream, labelspace, min_image_period_s, viewer=url)
    for kind, topic in asdict(topics).items():
        if topic:
            runtime.subscribe(topic, lambda msg, kind=kind: recorder.handle(kind, msg))
    return recorder
