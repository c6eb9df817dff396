"""The look-around panorama: view order, view choice, layout and marks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from localnav_ros.prompting import (
    MarksConfig,
    PanoramaConfig,
    PromptError,
    camera_yaw_rad,
    order_views,
    room_colour,
    stitch_panorama,
)
from localnav_ros.scene_graph.types import SceneGraph
from tests.prompting.scenes import box_object, camera_at, grey_frame


def turn_frames(yaws_deg: list[float]) -> list:
    """One frame per heading, stamped in list order, each a different grey."""
    return [
        grey_frame(camera_at((0.0, 0.0, 1.0), math.radians(y)), stamp_ns=1000 * i, value=(10 + 20 * i) % 256)
        for i, y in enumerate(yaws_deg)
    ]


def test_camera_yaw_is_the_optical_axis_heading() -> None:
    assert camera_yaw_rad(camera_at((1.0, 2.0, 1.0), 0.7)) == pytest.approx(0.7)


def test_views_run_clockwise_from_the_first_heading_whatever_the_arrival_order() -> None:
    frames = turn_frames([30.0, 300.0, 120.0, 210.0])
    shuffled = [frames[2], frames[0], frames[3], frames[1]]
    ordered = order_views(shuffled, views=6)
    # Clockwise from 30 deg: 300 (-60), 210 (-180), 120 (-270).
    assert [f.stamp_ns for _, f in ordered] == [0, 1000, 3000, 2000]
    assert [round(math.degrees(a)) for a, _ in ordered] == [0, 90, 180, 270]


def test_a_long_turn_keeps_the_views_nearest_even_headings() -> None:
    frames = turn_frames([-5.0 * i for i in range(72)])  # a clockwise turn at 5 deg per frame
    ordered = order_views(frames, views=4)
    assert [round(math.degrees(a)) for a, _ in ordered] == [0, 90, 180, 270]


def test_panorama_tiles_are_side_by_side_in_view_order() -> None:
    frames = turn_frames([0.0, 180.0, 90.0, 270.0])
    pano = stitch_panorama(SceneGraph(), frames, PanoramaConfig(views=4, view_width_px=160, view_height_px=90), MarksConfig())
    assert pano.image.shape == (90, 640, 3)
    # Clockwise from 0: 270 (stamp 3000, grey 70), 180 (1000, 30), 90 (2000, 50).
    assert [int(pano.image[45, 80 + 160 * k, 0]) for k in range(4)] == [10, 70, 30, 50]
    assert pano.stamps_ns == (0, 3000, 1000, 2000)


def test_objects_are_marked_in_the_view_that_sees_them() -> None:
    graph = SceneGraph(objects={
        1: box_object(1, "sofa", (0.0, -4.0, 1.0), 0.3, 0),  # to the right: the 270 deg view
        2: box_object(2, "lamp", (-4.0, 0.0, 1.0), 0.3, 1),  # behind: the 180 deg view
    })
    pano = stitch_panorama(graph, turn_frames([0.0, 90.0, 180.0, 270.0]), PanoramaConfig(views=4), MarksConfig())
    assert sorted((view, m.object_id) for view, m in pano.marks) == [(1, 1), (2, 2)]
    assert pano.marked_object_ids == (1, 2)
    view, mark = next((v, m) for v, m in pano.marks if m.object_id == 1)
    assert mark.u_px == pytest.approx(159.5, abs=0.01)
    assert tuple(pano.image[90, 320 * view + 160]) == room_colour(0)


def test_no_frames_is_an_error_naming_the_window() -> None:
    with pytest.raises(PromptError, match="no frames for the panorama; check the look-around window"):
        stitch_panorama(SceneGraph(), [], PanoramaConfig(), MarksConfig())


def test_zero_views_is_an_error() -> None:
    with pytest.raises(PromptError, match="panorama views 0 must be positive"):
        order_views(turn_frames([0.0]), views=0)


def test_panorama_is_deterministic() -> None:
    graph = SceneGraph(objects={1: box_object(1, "sofa", (0.0, -4.0, 1.0), 0.3, 0)})
    a = stitch_panorama(graph, turn_frames([0.0, 90.0, 180.0, 270.0]), PanoramaConfig(), MarksConfig())
    b = stitch_panorama(graph, turn_frames([0.0, 90.0, 180.0, 270.0]), PanoramaConfig(), MarksConfig())
    assert np.array_equal(a.image, b.image)
