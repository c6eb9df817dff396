"""The look-around panorama: frames of a 360 degree turn, in yaw order, side by side, marked.

explore(room) ends with the robot turning on the spot; the navigator's DecisionRequest names the
time window and the composer keeps the frames stamped inside it. A view to the right of another
one looks further clockwise, so views are ordered by clockwise angle from the first frame's
heading: the strip then reads left to right like one wide image starting where the turn began.
At most `views` frames are kept, the ones nearest to evenly spaced headings, so a 15 Hz stream
does not give a 150-view strip.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from localnav_ros.prompting.errors import PromptError
from localnav_ros.prompting.marks import CameraFrame, Mark, MarksConfig, set_of_marks
from localnav_ros.scene_graph.types import SceneGraph

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class PanoramaConfig:
    """Panorama layout: how many views, and each view's size in pixels."""

    views: int = 6
    view_width_px: int = 320
    view_height_px: int = 180


@dataclass(frozen=True)
class Panorama:
    """A stitched panorama and what is on it.

    Attributes:
        image: (view_height_px, n * view_width_px, 3) uint8 RGB.
        stamps_ns: capture stamps of the views, left to right.
        clockwise_rad: each view's clockwise angle from the first frame's heading, left to right.
        marks: (view index, mark) pairs; mark pixels are within that view.
    """

    image: np.ndarray
    stamps_ns: tuple[int, ...]
    clockwise_rad: tuple[float, ...]
    marks: tuple[tuple[int, Mark], ...]

    @property
    def marked_object_ids(self) -> tuple[int, ...]:
        """Ids of every object marked in any view, ascending."""
        return tuple(sorted({m.object_id for _, m in self.marks}))


def camera_yaw_rad(T_map_optical: np.ndarray) -> float:
    """Heading (counter-clockwise from map x) of the optical axis (z) projected on the ground."""
    z_axis = np.asarray(T_map_optical)[:3, 2]
    return math.atan2(float(z_axis[1]), float(z_axis[0]))


def order_views(frames: Sequence[CameraFrame], views: int) -> list[tuple[float, CameraFrame]]:
    """Up to `views` frames nearest to evenly spaced headings, left to right, with their clockwise angle."""
    if views <= 0:
        raise PromptError(f"panorama views {views} must be positive")
    by_time = sorted(frames, key=lambda f: f.stamp_ns)
    if not by_time:
        return []
    start = camera_yaw_rad(by_time[0].T_map_optical)
    angles = [((start - camera_yaw_rad(f.T_map_optical)) % TWO_PI, f) for f in by_time]
    if len(angles) > views:
        unused = list(range(len(angles)))
        chosen: list[int] = []
        for k in range(views):
            target = k * TWO_PI / views

            def gap(i: int, target: float = target) -> tuple[float, int]:
                d = abs(angles[i][0] - target) % TWO_PI
                return (min(d, TWO_PI - d), i)

            best = min(unused, key=gap)
            unused.remove(best)
            chosen.append(best)
        angles = [angles[i] for i in chosen]
    return sorted(angles, key=lambda a: (a[0], a[1].stamp_ns))


def stitch_panorama(
    graph: SceneGraph, frames: Sequence[CameraFrame], config: PanoramaConfig, marks_config: MarksConfig
) -> Panorama:
    """The panorama of the look-around frames, each view marked with the graph's visible objects."""
    ordered = order_views(frames, config.views)
    if not ordered:
        raise PromptError("no frames for the panorama; check the look-around window against the rgb stamps")
    tiles: list[np.ndarray] = []
    marks: list[tuple[int, Mark]] = []
    for index, (_, frame) in enumerate(ordered):
        tile, tile_marks = set_of_marks(graph, frame, config.view_width_px, config.view_height_px, marks_config)
        tiles.append(tile)
        marks.extend((index, m) for m in tile_marks)
    return Panorama(
        image=np.hstack(tiles),
        stamps_ns=tuple(f.stamp_ns for _, f in ordered),
        clockwise_rad=tuple(a for a, _ in ordered),
        marks=tuple(marks),
    )
