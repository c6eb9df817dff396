"""The scene graph as a visualization_msgs/MarkerArray for RViz: rooms, objects with ids, frontiers.

One DELETEALL first, so markers of deleted nodes disappear; then rooms (spheres lifted above the
map, with an "R<id>" text), objects (their bounding boxes, with "O<id> <label>" text), the
room-object edges (a line from each room to each of its objects, as Hydra draws its layers),
frontiers (spheres sized by voxel count: orange, yellow when near a door or stairs) and the
robot's path so far (a line strip).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from localnav_ros.msgs import header, make
from localnav_ros.scene_graph.types import SceneGraph

CUBE, SPHERE, LINE_STRIP, LINE_LIST, TEXT_VIEW_FACING = 1, 2, 4, 5, 9
ADD, DELETEALL = 0, 3
ROOM_LIFT_M = 2.0


def _pose(x: float, y: float, z: float) -> Any:
    return make(
        "geometry_msgs/msg/Pose",
        position=make("geometry_msgs/msg/Point", x=float(x), y=float(y), z=float(z)),
        orientation=make("geometry_msgs/msg/Quaternion", w=1.0),
    )


def _marker(hdr: Any, ns: str, marker_id: int, kind: int, position: tuple, scale: tuple, rgba: tuple, text: str = "") -> Any:
    return make(
        "visualization_msgs/msg/Marker",
        header=hdr, ns=ns, id=int(marker_id), type=kind, action=ADD, pose=_pose(*position),
        scale=make("geometry_msgs/msg/Vector3", x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
        color=make("std_msgs/msg/ColorRGBA", r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
        text=text, frame_locked=False,
    )


def _point(xyz: Sequence[float]) -> Any:
    return make("geometry_msgs/msg/Point", x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def _lines(hdr: Any, ns: str, kind: int, points: list, width_m: float, rgba: tuple) -> Any:
    line = _marker(hdr, ns, 0, kind, (0.0, 0.0, 0.0), (width_m, 0.0, 0.0), rgba)
    line.points = [_point(p) for p in points]
    return line


def to_marker_array(graph: SceneGraph, frame_id: str, path_m: Sequence[Sequence[float]] = ()) -> Any:
    """A visualization_msgs/msg/MarkerArray of graph, stamped with graph.stamp_ns in frame_id;
    path_m: the robot's positions so far (map frame, oldest first), drawn as a line."""
    hdr = header(graph.stamp_ns, frame_id)
    markers = [make("visualization_msgs/msg/Marker", header=hdr, action=DELETEALL)]
    for room in sorted(graph.rooms.values(), key=lambda r: r.id):
        x, y, z = room.position_m
        markers.append(_marker(hdr, "rooms", room.id, SPHERE, (x, y, z + ROOM_LIFT_M), (0.4, 0.4, 0.4), (0.2, 0.4, 1.0, 0.9)))
        markers.append(_marker(hdr, "room_labels", room.id, TEXT_VIEW_FACING, (x, y, z + ROOM_LIFT_M + 0.4),
                               (0.0, 0.0, 0.3), (1.0, 1.0, 1.0, 1.0), f"R{room.id} {room.label}".strip()))
    for obj in sorted(graph.objects.values(), key=lambda o: o.id):
        size = tuple(max(b - a, 0.05) for a, b in zip(obj.bbox_min_m, obj.bbox_max_m))
        centre = tuple((a + b) / 2 for a, b in zip(obj.bbox_min_m, obj.bbox_max_m))
        markers.append(_marker(hdr, "objects", obj.id, CUBE, centre, size, (0.1, 0.8, 0.3, 0.5)))
        markers.append(_marker(hdr, "object_labels", obj.id, TEXT_VIEW_FACING,
                               (centre[0], centre[1], obj.bbox_max_m[2] + 0.2), (0.0, 0.0, 0.2),
                               (1.0, 1.0, 1.0, 1.0), f"O{obj.id} {obj.label}"))
    edges = []
    for obj in sorted(graph.objects.values(), key=lambda o: o.id):
        room = graph.rooms.get(obj.room_id) if obj.room_id is not None else None
        if room is not None:
            x, y, z = room.position_m
            edges += [(x, y, z + ROOM_LIFT_M), tuple((a + b) / 2 for a, b in zip(obj.bbox_min_m, obj.bbox_max_m))]
    if edges:
        markers.append(_lines(hdr, "room_object_edges", LINE_LIST, edges, 0.02, (0.6, 0.6, 0.6, 0.6)))
    for index, frontier in enumerate(sorted(graph.frontiers.values(), key=lambda f: f.id)):
        radius = min(0.15 + 0.001 * frontier.size_voxels, 0.6)
        colour = (1.0, 0.9, 0.1, 0.9) if frontier.near_door or frontier.near_stairs else (1.0, 0.5, 0.0, 0.9)
        markers.append(_marker(hdr, "frontiers", index, SPHERE, frontier.position_m, (radius,) * 3, colour))
    if len(path_m) > 1:
        markers.append(_lines(hdr, "path", LINE_STRIP, list(path_m), 0.05, (1.0, 0.2, 0.8, 0.9)))
    return make("visualization_msgs/msg/MarkerArray", markers=markers)
