"""Colour words from rendered simulator images: robust to shading and tint, unsure when mixed."""

import numpy as np
import pytest

from localnav_ros.geometry import R_BODY_OPTICAL, make_transform
from localnav_ros.prompting import CameraFrame
from localnav_ros.prompting.colours import UNSURE, goal_colour, name_colour, name_from_counts, object_votes
from localnav_ros.scene_graph.types import ObjectNode
from localnav_ros.sim import ZED2I_640X360, Box, Home, Renderer, SimObject
from localnav_ros.sim.boxes import boxes_to_mesh
from localnav_ros.sim.priors import COLOURS_RGB

# Object ids set the renderer's per-instance tint: 0.85 + 0.3 * frac(id * 0.7548776662).
DARKEST_TINT_ID, BRIGHTEST_TINT_ID = 53, 49


def _pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return make_transform(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ R_BODY_OPTICAL, (x, y, z))


def _home(parts: list[tuple[int, str, tuple[float, float, float], tuple[float, float, float]]]) -> Home:
    """A floor and the given (id, colour, box min, box max) objects, each one box."""
    boxes = [Box((-5.0, -5.0, -0.1), (5.0, 5.0, 0.0), 0, 2)]
    objects = []
    for object_id, colour, lo, hi in parts:
        boxes.append(Box(lo, hi, object_id, 3))
        centre = tuple((a + b) / 2 for a, b in zip(lo, hi))
        objects.append(SimObject(object_id, "chair", 3, centre, lo, hi, 1, (colour,)))
    v, t, inst, cat = boxes_to_mesh(boxes)
    return Home(0, (), (), tuple(objects), 3.0, v, t, inst, cat, tuple(boxes))


def _frame(home: Home, x: float, y: float, yaw: float) -> CameraFrame:
    T = _pose(x, y, 1.0, yaw)
    rendered = Renderer(home, ZED2I_640X360).render(T)
    return CameraFrame(rgb=rendered.rgb, K=ZED2I_640X360.matrix, T_map_optical=T, depth_m=rendered.depth_m)


def _node(object_id: int, lo: tuple[float, ...], hi: tuple[float, ...]) -> ObjectNode:
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi))
    return ObjectNode(id=object_id, label="chair", position_m=centre, bbox_min_m=lo, bbox_max_m=hi)


def object_colours(nodes: list[ObjectNode], frames: list[CameraFrame]) -> dict[int, str]:
    return {i: name_from_counts(c) for i, c in object_votes(nodes, frames).items()}


@pytest.mark.parametrize("colour", sorted(COLOURS_RGB))
@pytest.mark.parametrize("object_id", [DARKEST_TINT_ID, BRIGHTEST_TINT_ID])
def test_a_coloured_box_is_named_right_from_every_side_and_tint(colour, object_id):
    lo, hi = (-0.4, -0.4, 0.0), (0.4, 0.4, 0.8)
    home = _home([(object_id, colour, lo, hi)])
    # Seen from -x, +x, -y and +y: the faces get the light at different angles, so different shades.
    for x, y, yaw in [(-2.5, 0.3, 0.0), (2.5, -0.3, np.pi), (0.3, -2.5, np.pi / 2), (-0.3, 2.5, -np.pi / 2)]:
        frame = _frame(home, x, y, yaw)
        assert object_colours([_node(object_id, lo, hi)], [frame])[object_id] == colour, (x, y)


def test_a_dim_white_box_and_a_bright_grey_box_are_told_apart():
    white, grey = ((-1.2, -0.4, 0.0), (-0.4, 0.4, 0.8)), ((0.4, -0.4, 0.0), (1.2, 0.4, 0.8))
    home = _home([(DARKEST_TINT_ID, "white", *white), (BRIGHTEST_TINT_ID, "grey", *grey)])
    frame = _frame(home, 0.0, -3.0, np.pi / 2)
    named = object_colours([_node(DARKEST_TINT_ID, *white), _node(BRIGHTEST_TINT_ID, *grey)], [frame])
    assert named == {DARKEST_TINT_ID: "white", BRIGHTEST_TINT_ID: "grey"}


def test_a_box_holding_two_colours_half_and_half_is_unsure():
    red, blue = ((-0.4, -0.4, 0.0), (0.0, 0.4, 0.8)), ((0.0, -0.4, 0.0), (0.4, 0.4, 0.8))
    home = _home([(3, "red", *red), (5, "blue", *blue)])
    frame = _frame(home, 0.0, -2.5, np.pi / 2)
    # One scene-graph object whose box spans both halves, as a merged detection would.
    assert object_colours([_node(9, (-0.4, -0.4, 0.0), (0.4, 0.4, 0.8))], [frame])[9] == UNSURE


def test_an_object_out_of_view_or_without_depth_is_unsure():
    lo, hi = (-0.4, -0.4, 0.0), (0.4, 0.4, 0.8)
    home = _home([(3, "red", lo, hi)])
    behind = _frame(home, -2.5, 0.0, np.pi)
    no_depth = CameraFrame(rgb=behind.rgb, K=behind.K, T_map_optical=behind.T_map_optical)
    assert object_colours([_node(3, lo, hi)], [behind, no_depth])[3] == UNSURE


def test_pixels_of_no_named_colour_are_unsure():
    assert name_colour(np.tile([[60, 200, 200]], (500, 1)).astype(np.uint8)) == UNSURE  # cyan
    assert name_colour(np.tile([[200, 40, 40]], (5, 1)).astype(np.uint8)) == UNSURE  # too few pixels


def test_a_goal_text_names_its_colour():
    assert goal_colour("a blue table") == "blue"
    assert goal_colour("gray sofa") == "grey"
    assert goal_colour("a chair with a person sitting on it") is None


def test_the_composer_names_the_colours_of_a_colour_goals_candidates_only():
    from localnav_ros.prompting import Composer
    from localnav_ros.scene_graph.types import SceneGraph

    chair, table = ((-1.2, -0.4, 0.0), (-0.4, 0.4, 0.8)), ((0.4, -0.4, 0.0), (1.2, 0.4, 0.8))
    home = _home([(3, "red", *chair), (5, "blue", *table)])
    frame = _frame(home, 0.0, -3.0, np.pi / 2)
    objects = {3: _node(3, *chair), 5: ObjectNode(5, "table", (0.8, 0.0, 0.4), table[0], table[1])}
    graph = SceneGraph(objects=objects, agent_position_m=(0.0, -3.0, 0.0))
    composer = Composer()
    assert "chair_O(3) (red), table_O(5)\n" in composer.compose(graph, "a red chair", frame=frame).text
    # The colour seen stays with the object when it is out of view.
    assert "chair_O(3) (red)" in composer.compose(graph, "a red chair").text
    assert "chair_O(3), table_O(5)\n" in Composer().compose(graph, "a chair", frame=frame).text
