"""Scenes for the prompting tests: a fixed graph, a long row of objects, cameras and frames."""

from __future__ import annotations

import numpy as np

from localnav_ros.geometry import R_BODY_OPTICAL, make_transform
from localnav_ros.navigator.history import HistoryEntry, Outcome
from localnav_ros.prompting import CameraFrame
from localnav_ros.scene_graph.types import ObjectNode, RoomNode, SceneGraph

K_640 = np.array([[320.0, 0.0, 319.5], [0.0, 320.0, 179.5], [0.0, 0.0, 1.0]])


def box_object(oid: int, label: str, centre: tuple[float, float, float], half_m: float, room: int | None) -> ObjectNode:
    """An object with a cubic box of half-size half_m around centre."""
    lo = tuple(c - half_m for c in centre)
    hi = tuple(c + half_m for c in centre)
    return ObjectNode(id=oid, label=label, position_m=centre, bbox_min_m=lo, bbox_max_m=hi, room_id=room)


def fixed_graph() -> SceneGraph:
    """Two rooms, five objects (one unassigned), the agent in R(0) beside the chair."""
    objects = [
        box_object(1, "chair", (1.5, 2.0, 0.45), 0.25, 0),
        box_object(2, "dining table", (2.6, 2.5, 0.4), 0.35, 0),
        box_object(3, "sofa", (7.0, 1.0, 0.4), 0.5, 1),
        box_object(5, "tv_monitor", (8.0, 3.0, 1.0), 0.3, 1),
        box_object(7, "plant", (4.5, 0.5, 0.3), 0.2, None),
    ]
    rooms = [
        RoomNode(id=0, position_m=(2.0, 2.0, 0.0), place_ids=(10, 11, 12)),
        RoomNode(id=1, position_m=(7.0, 2.0, 0.0), label="living room", place_ids=(13, 14)),
    ]
    return SceneGraph(
        stamp_ns=5_000_000_000,
        objects={o.id: o for o in objects},
        rooms={r.id: r for r in rooms},
        room_edges=[(0, 1)],
        agent_position_m=(1.0, 2.0, 0.0),
        current_room_id=0,
    )


def fixed_history() -> list[HistoryEntry | str]:
    """Two past actions: a ready line and an entry."""
    return ["navigate(2): reached", HistoryEntry("explore", "R(1)", Outcome.FAILED, "unreachable")]


def camera_at(position_m: tuple[float, float, float], yaw_rad: float) -> np.ndarray:
    """T_map_optical of a level camera at position_m looking along yaw_rad (counter-clockwise from x)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    R_map_body = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return make_transform(R_map_body @ R_BODY_OPTICAL, position_m)


def grey_frame(T_map_optical: np.ndarray, depth_m: np.ndarray | None = None, stamp_ns: int = 0, value: int = 90) -> CameraFrame:
    """A uniform 640x360 frame with the 640x360 intrinsics."""
    rgb = np.full((360, 640, 3), value, dtype=np.uint8)
    return CameraFrame(rgb=rgb, K=K_640, T_map_optical=T_map_optical, depth_m=depth_m, stamp_ns=stamp_ns)


def large_graph(n_objects: int) -> SceneGraph:
    """Three rooms with n_objects along a line from the agent, every tenth a bed."""
    objects = {}
    for i in range(n_objects):
        label = "bed" if i % 10 == 9 else "chair"
        objects[i] = box_object(i, label, (0.5 + 0.2 * i, 0.0, 0.4), 0.05, i % 3)
    rooms = {r: RoomNode(id=r, position_m=(float(r), 0.0, 0.0)) for r in range(3)}
    return SceneGraph(objects=objects, rooms=rooms, agent_position_m=(0.0, 0.0, 0.0), current_room_id=0)
