"""The scene graph on RViz: rooms, objects, their edges, frontiers and the robot's path."""

from localnav_ros.adapters.markers import LINE_LIST, LINE_STRIP, to_marker_array
from localnav_ros.scene_graph.types import Frontier, ObjectNode, RoomNode, SceneGraph


def graph() -> SceneGraph:
    return SceneGraph(
        stamp_ns=5,
        rooms={1: RoomNode(1, (0.0, 0.0, 0.0), "kitchen")},
        objects={3: ObjectNode(3, "chair", (1.0, 1.0, 0.5), (0.5, 0.5, 0.0), (1.5, 1.5, 1.0), room_id=1),
                 4: ObjectNode(4, "lamp", (3.0, 0.0, 0.5), (2.8, -0.2, 0.0), (3.2, 0.2, 1.0))},
        frontiers={11: Frontier(11, (2.0, 0.0, 0.75), 120, near_door=True, near_stairs=False, room_id=1)},
    )


def by_ns(markers):
    return {m.ns: m for m in markers.markers if m.ns}


def test_markers_clear_then_draw_rooms_objects_edges_and_frontiers():
    markers = to_marker_array(graph(), "odom").markers
    assert markers[0].action == 3  # DELETEALL: markers of deleted nodes disappear
    assert [m.ns for m in markers[1:]] == ["rooms", "room_labels", "objects", "object_labels", "objects",
                                           "object_labels", "room_object_edges", "frontiers"]
    assert markers[4].text == "O3 chair" and markers[1].header.frame_id == "odom"


def test_each_object_of_a_room_is_joined_to_it_and_an_unassigned_one_is_not():
    edges = by_ns(to_marker_array(graph(), "map"))["room_object_edges"]
    assert edges.type == LINE_LIST and edges.header.frame_id == "map"
    assert [(p.x, p.y, p.z) for p in edges.points] == [(0.0, 0.0, 2.0), (1.0, 1.0, 0.5)]


def test_the_path_so_far_is_a_line_strip_and_a_single_point_is_no_line():
    path = [(0.0, 0.0, 0.9), (0.5, 0.0, 0.9), (1.0, 0.2, 0.9)]
    line = by_ns(to_marker_array(graph(), "map", path))["path"]
    assert line.type == LINE_STRIP and [(p.x, p.y) for p in line.points] == [(0.0, 0.0), (0.5, 0.0), (1.0, 0.2)]
    assert "path" not in by_ns(to_marker_array(graph(), "map", path[:1]))
