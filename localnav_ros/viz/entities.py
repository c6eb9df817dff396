"""Graph messages as rerun entities: one pure function per message kind, (entity path, archetype) pairs.

The 3D view is the odometry frame, which our builder uses as map (`world/`, z up); 2D views sit
under `camera/` and `prompt/`, text under `text/`, commands under `commands/`. Ids in labels are
the ones the decider sees (`O12`, `R3`, `f7`) so a recording can be read next to its prompts.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import rerun as rr

from localnav_ros.msgs import depth_to_metres, image_to_numpy, image_to_rgb
from localnav_ros.scene_graph.types import SceneGraph

Entity = tuple[str, Any]

ROOM_RGB = (230, 159, 0)
OBJECT_RGB = (0, 114, 178)
FRONTIER_RGB = (213, 94, 0)
PLACE_RGB = (150, 150, 150)
TRAJECTORY_RGB = (0, 158, 115)
GOAL_RGB = (204, 121, 167)
JPEG_QUALITY = 85
"""Colour images are stored as JPEG: a raw 640x360 frame is 0.7 MB, a JPEG about a tenth."""


def rgb_entities(msg: Any, path: str = "camera/rgb") -> list[Entity]:
    """A colour sensor_msgs/Image as a JPEG-compressed RGB image."""
    return [(path, rr.Image(image_to_rgb(msg)).compress(jpeg_quality=JPEG_QUALITY))]


def depth_entities(msg: Any, path: str = "camera/depth") -> list[Entity]:
    """A depth image (32FC1 m or 16UC1 mm) as a depth image in metres (invalid pixels 0)."""
    depth_m = np.nan_to_num(depth_to_metres(msg), nan=0.0)
    return [(path, rr.DepthImage(depth_m, meter=1.0))]


def semantics_entities(msg: Any, path: str = "camera/semantics") -> list[Entity]:
    """A mono16 label image as a segmentation image (class ids = label-space indices)."""
    return [(path, rr.SegmentationImage(image_to_numpy(msg)))]


def scene_graph_entities(graph: SceneGraph, root: str = "world/scene_graph") -> list[Entity]:
    """Rooms (points), objects (boxes), places and frontiers (points), ids and names as labels."""
    rooms = sorted(graph.rooms.values(), key=lambda r: r.id)
    objects = sorted(graph.objects.values(), key=lambda o: o.id)
    frontiers = sorted(graph.frontiers.values(), key=lambda f: f.id)
    places = sorted(graph.places.values(), key=lambda p: p.id)
    mins = np.array([o.bbox_min_m for o in objects], float).reshape(-1, 3)
    maxs = np.array([o.bbox_max_m for o in objects], float).reshape(-1, 3)
    return [
        (f"{root}/rooms", rr.Points3D(_xyz(r.position_m for r in rooms), radii=0.15, colors=ROOM_RGB,
                                      labels=[f"R{r.id} {r.label}".strip() for r in rooms])),
        (f"{root}/objects", rr.Boxes3D(mins=mins, sizes=maxs - mins, colors=OBJECT_RGB,
                                       labels=[f"O{o.id} {o.label}" for o in objects])),
        (f"{root}/frontiers", rr.Points3D(_xyz(f.position_m for f in frontiers), radii=0.1, colors=FRONTIER_RGB,
                                          labels=[f"f{f.id}" for f in frontiers])),
        (f"{root}/places", rr.Points3D(_xyz(p.position_m for p in places), radii=0.03, colors=PLACE_RGB)),
    ]


def trajectory_entities(positions_m: Sequence[tuple[float, float, float]], path: str = "world/trajectory") -> list[Entity]:
    """The travelled path as one line strip and the newest position as a point."""
    strip = _xyz(positions_m)
    return [(path, rr.LineStrips3D([strip], colors=TRAJECTORY_RGB)),
            ("world/agent", rr.Points3D(strip[-1:], radii=0.12, colors=TRAJECTORY_RGB, labels=["agent"]))]


def pose_goal_entities(msg: Any, path: str, label: str) -> list[Entity]:
    """A geometry_msgs/Pose (point goal, operator target) as a labelled point."""
    p = msg.position
    return [(path, rr.Points3D([[p.x, p.y, p.z]], radii=0.2, colors=GOAL_RGB, labels=[label]))]


def prompt_entities(msg: Any) -> list[Entity]:
    """A localnav_msgs/Prompt: its text, and its set-of-marks image and panorama when it has them."""
    entities: list[Entity] = [("text/prompt", rr.TextDocument(msg.text))]
    for name, image in (("image", msg.image), ("panorama", msg.panorama)):
        if int(image.width) and int(image.height):
            entities.append((f"prompt/{name}", rr.Image(image_to_rgb(image)).compress(jpeg_quality=JPEG_QUALITY)))
    return entities


def decision_entities(msg: Any) -> list[Entity]:
    """A localnav_msgs/Decision: the parsed action as a log line, the raw model text as a document."""
    verdict = f"{msg.action}({msg.argument})" if msg.valid else f"invalid: {msg.invalid_reason}"
    line = (f"[{msg.request_id}] {verdict}  {msg.prompt_tokens}+{msg.generated_tokens} tokens, "
            f"{msg.prompt_seconds + msg.generation_seconds:.2f} s ({msg.backend})")
    level = rr.TextLogLevel.INFO if msg.valid else rr.TextLogLevel.WARN
    return [("text/decisions", rr.TextLog(line, level=level)), ("text/response", rr.TextDocument(msg.raw_text))]


def cmd_vel_entities(msg: Any, root: str = "commands/cmd_vel") -> list[Entity]:
    """A geometry_msgs/TwistStamped as three scalar series (vx, vy in m/s, wz in rad/s)."""
    t = msg.twist
    return [(f"{root}/vx_mps", rr.Scalars(t.linear.x)), (f"{root}/vy_mps", rr.Scalars(t.linear.y)),
            (f"{root}/wz_radps", rr.Scalars(t.angular.z))]


def _xyz(points: Any) -> np.ndarray:
    return np.array([tuple(p) for p in points], dtype=float).reshape(-1, 3)


POSE_COMMAND_NAMES = {0: "STOP", 1: "WALK_TO", 2: "TURN_TO", 3: "LOOK_AROUND"}
"""localnav_msgs/PoseCommand constants."""


def pose_command_entities(msg: Any) -> list[Entity]:
    """A localnav_msgs/PoseCommand: the operator's instruction as a log line and its target as a point."""
    name = POSE_COMMAND_NAMES.get(int(msg.command), f"command {int(msg.command)}")
    return [("text/pose_commands", rr.TextLog(f"{name}: {msg.text}")),
            *pose_goal_entities(msg.target, "world/pose_command", name)]
