"""Set-of-marks: projection, visibility against depth, and the drawn ids."""

from __future__ import annotations

import numpy as np
import pytest

from localnav_ros.prompting import CameraFrame, MarksConfig, PromptError, project, room_colour, set_of_marks
from localnav_ros.scene_graph.types import SceneGraph
from tests.prompting.scenes import K_640, box_object, camera_at, grey_frame

CAMERA = camera_at((0.0, 0.0, 1.0), 0.0)


def graph_of(*objects) -> SceneGraph:
    return SceneGraph(objects={o.id: o for o in objects})


def test_a_point_ahead_and_left_projects_left_of_centre() -> None:
    uv, z = project(np.array([[4.0, 1.0, 1.0], [4.0, 0.0, 0.0]]), K_640, CAMERA)
    np.testing.assert_allclose(uv, [[239.5, 179.5], [319.5, 259.5]])
    np.testing.assert_allclose(z, [4.0, 4.0])


def test_mark_sits_at_the_projected_pixel_in_its_room_colour() -> None:
    graph = graph_of(box_object(4, "chair", (4.0, 1.0, 1.0), 0.3, 2), box_object(9, "lamp", (5.0, -1.0, 1.5), 0.2, None))
    image, marks = set_of_marks(graph, grey_frame(CAMERA), 640, 360, MarksConfig())
    by_id = {m.object_id: m for m in marks}
    assert sorted(by_id) == [4, 9]
    assert (by_id[4].u_px, by_id[4].v_px) == pytest.approx((239.5, 179.5))
    assert by_id[9].u_px == pytest.approx(319.5 + 320.0 / 5.0)
    assert tuple(image[180, 240]) == room_colour(2)
    assert tuple(image[int(round(by_id[9].v_px)), int(round(by_id[9].u_px))]) == room_colour(None)
    assert image.shape == (360, 640, 3) and image.dtype == np.uint8


def test_id_text_is_drawn_beside_the_mark() -> None:
    graph = graph_of(box_object(4, "chair", (4.0, 1.0, 1.0), 0.3, 2))
    image, _ = set_of_marks(graph, grey_frame(CAMERA), 640, 360, MarksConfig())
    blank = grey_frame(CAMERA).rgb
    changed = np.argwhere(np.any(image != blank, axis=2))
    # Dot and label box stay near the projected point, label to the upper right.
    assert changed[:, 1].min() >= 230 and changed[:, 1].max() <= 275
    assert changed[:, 0].min() >= 150 and changed[:, 0].max() <= 190
    box = image[160:176, 246:262]
    assert np.any(np.all(box == 255, axis=2)) or np.any(np.all(box == 0, axis=2))


def test_objects_behind_the_camera_or_outside_the_frame_get_no_mark() -> None:
    graph = graph_of(
        box_object(1, "chair", (-3.0, 0.0, 1.0), 0.2, 0),
        box_object(2, "chair", (2.0, 5.0, 1.0), 0.2, 0),
        box_object(3, "chair", (0.05, 0.0, 1.0), 0.01, 0),
        box_object(4, "chair", (3.0, 0.0, 1.0), 0.2, 0),
    )
    image, marks = set_of_marks(graph, grey_frame(CAMERA), 640, 360, MarksConfig())
    assert [m.object_id for m in marks] == [4]


def depth_wall(distance_m: float) -> np.ndarray:
    """Depth image of a wall facing the camera at distance_m."""
    return np.full((360, 640), distance_m, dtype=np.float32)


def test_an_object_behind_a_wall_gets_no_mark() -> None:
    graph = graph_of(box_object(4, "chair", (4.0, 1.0, 1.0), 0.3, 2))
    _, marks = set_of_marks(graph, grey_frame(CAMERA, depth_wall(2.0)), 640, 360, MarksConfig())
    assert marks == ()


def test_an_object_whose_front_the_depth_sees_is_marked() -> None:
    big = box_object(4, "sofa", (4.0, 0.0, 1.0), 0.8, 2)
    # The depth image sees the sofa's front, 0.8 m before its centroid: that is the object itself.
    _, marks = set_of_marks(graph_of(big), grey_frame(CAMERA, depth_wall(3.2)), 640, 360, MarksConfig())
    assert [m.object_id for m in marks] == [4]
    _, hidden = set_of_marks(graph_of(big), grey_frame(CAMERA, depth_wall(2.5)), 640, 360, MarksConfig())
    assert hidden == ()


def test_unknown_depth_hides_nothing() -> None:
    graph = graph_of(box_object(4, "chair", (4.0, 1.0, 1.0), 0.3, 2))
    depth = depth_wall(1.0)
    depth[170:190, 230:250] = np.nan
    _, marks = set_of_marks(graph, grey_frame(CAMERA, depth), 640, 360, MarksConfig())
    assert [m.object_id for m in marks] == [4]


def test_a_partly_unknown_depth_window_still_hides() -> None:
    graph = graph_of(box_object(4, "chair", (4.0, 1.0, 1.0), 0.3, 2))
    depth = depth_wall(1.0)
    depth[178:181, 238:241] = np.nan  # the centre of the 5x5 window is unknown, its rim a wall
    _, marks = set_of_marks(graph, grey_frame(CAMERA, depth), 640, 360, MarksConfig())
    assert marks == ()


def test_depth_at_another_resolution_is_sampled_at_the_same_place() -> None:
    graph = graph_of(box_object(4, "chair", (4.0, 1.0, 1.0), 0.3, 2), box_object(5, "chair", (4.0, -1.0, 1.0), 0.3, 2))
    depth = np.full((180, 320), 10.0, dtype=np.float32)
    depth[:, 160:] = 1.0  # a wall on the right half hides only the object on the right
    _, marks = set_of_marks(graph, grey_frame(CAMERA, depth), 640, 360, MarksConfig())
    assert [m.object_id for m in marks] == [4]


def test_a_larger_frame_is_resized_with_its_intrinsics() -> None:
    K = np.array([[640.0, 0.0, 639.5], [0.0, 640.0, 359.5], [0.0, 0.0, 1.0]])
    frame = CameraFrame(rgb=np.zeros((720, 1280, 3), np.uint8), K=K, T_map_optical=CAMERA)
    image, marks = set_of_marks(graph_of(box_object(4, "chair", (4.0, 1.0, 1.0), 0.3, 2)), frame, 640, 360, MarksConfig())
    assert image.shape == (360, 640, 3)
    assert (marks[0].u_px, marks[0].v_px) == pytest.approx((239.5, 179.5))


def test_marks_are_deterministic() -> None:
    graph = graph_of(*(box_object(i, "chair", (3.0 + 0.1 * i, 0.2 * i - 1.0, 1.0), 0.1, i % 4) for i in range(10)))
    a, _ = set_of_marks(graph, grey_frame(CAMERA), 640, 360, MarksConfig())
    b, _ = set_of_marks(graph, grey_frame(CAMERA), 640, 360, MarksConfig())
    assert a.tobytes() == b.tobytes()


def test_a_bgra_array_is_refused_with_the_remedy() -> None:
    with pytest.raises(PromptError, match=r"got \(360, 640, 4\) uint8; convert bgra8 first"):
        CameraFrame(rgb=np.zeros((360, 640, 4), np.uint8), K=K_640, T_map_optical=CAMERA)
