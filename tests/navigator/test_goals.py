"""Goal placement over the free-space places graph: objects, rooms, frontiers."""

import math

import pytest

from localnav_ros.navigator.config import NavigatorConfig
from localnav_ros.navigator.goals import FreeSpace, GoalRejected, object_goal, ranked_frontiers, room_goal
from localnav_ros.scene_graph.types import Frontier, ObjectNode, PlaceNode, RoomNode, SceneGraph

CONFIG = NavigatorConfig()


def _graph(places, edges=(), objects=(), rooms=(), frontiers=()):
    graph = SceneGraph()
    graph.places = {pid: PlaceNode(pid, (x, y, 0.0), room_id=room) for pid, (x, y, room) in places.items()}
    graph.place_edges = list(edges)
    graph.objects = {o.id: o for o in objects}
    graph.rooms = {r.id: r for r in rooms}
    graph.frontiers = {f.id: f for f in frontiers}
    return graph


def _box(object_id, x, y, half_x=0.2, half_y=0.2, label="chair"):
    return ObjectNode(object_id, label, (x, y, 0.5), (x - half_x, y - half_y, 0.0), (x + half_x, y + half_y, 1.0))


def test_the_candidate_nearest_by_path_wins_over_the_nearest_in_a_straight_line():
    # A (1, 1.3) is 1.6 m from the agent in a straight line but 14 m round a wall; B is 4 m along a corridor.
    places = {1: (0.0, 0.0, None), 2: (1.0, 0.0, None), 3: (2.0, 0.0, None), 4: (3.0, 0.0, None), 5: (3.0, 1.0, None),
              6: (-3.0, 0.0, None), 7: (-3.0, 4.0, None), 8: (1.0, 4.0, None), 9: (1.0, 1.3, None)}
    edges = [(1, 2), (2, 3), (3, 4), (4, 5), (1, 6), (6, 7), (7, 8), (8, 9)]
    graph = _graph(places, edges, [_box(3, 2.0, 1.5)])
    goal = object_goal(graph, 3, FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m), CONFIG)
    assert goal.position_m == (3.0, 1.0, 0.4)
    assert goal.yaw_rad == pytest.approx(math.atan2(0.5, -1.0))


def test_navigate_measures_reach_to_the_footprint_not_to_the_axis_aligned_box():
    # A sofa lying diagonally from (0, 0) to (2, 2): its box's corner (2, 0) is far from the sofa itself.
    sofa = ObjectNode(6, "sofa", (1.0, 1.0, 0.4), (0.0, 0.0, 0.0), (2.0, 2.0, 0.8),
                      footprint_m=((-0.3, 0.3), (0.3, -0.3), (2.3, 1.7), (1.7, 2.3)))
    graph = _graph({1: (2.1, -0.1, None), 2: (2.2, 0.8, None), 3: (3.0, -0.2, None)}, [(1, 2), (1, 3)], [sofa])
    goal = object_goal(graph, 6, FreeSpace(graph, (3.0, -0.2, 0.4), CONFIG.place_link_radius_m), CONFIG)
    assert goal.position_m[:2] == (2.2, 0.8)


def test_a_free_place_under_the_object_is_not_a_goal():
    graph = _graph({1: (0.0, 0.0, None), 2: (1.0, 0.0, None), 3: (2.0, 0.0, None)}, [(1, 2), (2, 3)],
                   [_box(4, 1.0, 0.0, half_x=0.5, half_y=0.5, label="table")])
    goal = object_goal(graph, 4, FreeSpace(graph, (1.0, 0.0, 0.4), CONFIG.place_link_radius_m), CONFIG)
    assert goal.position_m[:2] == (0.0, 0.0)


def test_without_a_place_in_reach_the_goal_stands_off_toward_the_agent():
    graph = _graph({1: (0.0, 0.0, None), 2: (1.0, 0.0, None)}, [(1, 2)], [_box(5, 2.5, 0.0, half_x=0.4)])
    goal = object_goal(graph, 5, FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m), CONFIG)
    assert goal.position_m == pytest.approx((1.7, 0.0, 0.4))
    assert goal.yaw_rad == pytest.approx(0.0)


def test_a_graph_without_places_still_gets_the_standoff_goal():
    graph = _graph({}, objects=[_box(5, 0.0, 3.0)])
    goal = object_goal(graph, 5, FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m), CONFIG)
    assert goal.position_m == pytest.approx((0.0, 2.2, 0.4))
    assert goal.yaw_rad == pytest.approx(math.pi / 2)


def test_objects_that_are_unknown_or_cut_off_are_rejected_with_a_reason():
    graph = _graph({1: (0.0, 0.0, None), 2: (10.0, 0.0, None)}, [], [_box(5, 10.5, 0.0)])
    free = FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m)
    assert object_goal(graph, 6, free, CONFIG) == GoalRejected("no object 6")
    assert object_goal(graph, 5, free, CONFIG) == GoalRejected("unreachable")


def test_a_room_goal_is_its_reachable_place_nearest_the_centre_or_its_centre_without_places():
    places = {1: (0.0, 0.0, 1), 2: (1.0, 0.0, 1), 3: (2.0, 0.0, 1), 4: (9.0, 0.0, 2)}
    rooms = [RoomNode(1, (1.2, 0.5, 0.0)), RoomNode(2, (9.0, 0.0, 0.0)), RoomNode(3, (0.0, 1.2, 0.0))]
    graph = _graph(places, [(1, 2), (2, 3)], rooms=rooms)
    free = FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m)
    assert room_goal(graph, 1, free).position_m == (1.0, 0.0, 0.4)
    assert room_goal(graph, 2, free) == GoalRejected("unreachable")
    assert room_goal(graph, 3, free).position_m == (0.0, 1.2, 0.4)
    assert room_goal(graph, 4, free) == GoalRejected("no room 4")


def test_frontiers_rank_doors_and_stairs_first_then_by_path_then_by_size():
    places = {i: (float(i), 0.0, None) for i in range(6)}
    frontiers = [Frontier(1, (1.0, 1.0, 0.0), 500), Frontier(2, (1.0, -1.0, 0.0), 900),
                 Frontier(3, (5.0, 1.0, 0.0), 10, near_stairs=True), Frontier(4, (4.0, 1.0, 0.0), 10, near_door=True),
                 Frontier(5, (3.0, 9.0, 0.0), 9999)]
    graph = _graph(places, [(i, i + 1) for i in range(5)], frontiers=frontiers)
    free = FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m)
    ranked = ranked_frontiers(graph, free)
    assert [f.id for f, _ in ranked] == [4, 3, 2, 1]  # 5 is out of reach of every place
    # Path over the places, then straight from the best-placed place within the link radius.
    assert [round(length, 2) for _, length in ranked] == [4.41, 5.41, 1.41, 1.41]
    assert [f.id for f, _ in ranked_frontiers(graph, free, [(4.0, 1.0, 0.0)], 0.75)] == [3, 2, 1]


def test_a_place_in_the_objects_room_wins_over_a_nearer_one_across_the_wall():
    # The agent stands in room 2 right behind the wall; the chair is in room 1, whose place is 8 m round the door.
    places = {1: (0.0, 0.0, 2), 2: (0.0, -1.0, 2), 3: (3.0, -1.0, None), 4: (3.0, 1.0, 1), 5: (1.0, 1.0, 1)}
    chair = ObjectNode(6, "chair", (0.5, 1.0, 0.5), (0.3, 0.8, 0.0), (0.7, 1.2, 1.0), room_id=1)
    graph = _graph(places, [(1, 2), (2, 3), (3, 4), (4, 5)], [chair])
    goal = object_goal(graph, 6, FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m), CONFIG)
    assert goal.position_m[:2] == (1.0, 1.0)


def test_a_spot_deep_in_the_success_zone_wins_over_a_nearer_one_on_its_rim():
    # Arrival counts 0.75 m short of the spot: aiming at (2, 0), 0.95 m from the box, the agent may
    # stop 1.7 m away. (2, 0.65), 0.3 m from the box, costs 0.65 m more path but keeps stops inside 1.05 m.
    places = {1: (0.0, 0.0, None), 2: (1.0, 0.0, None), 3: (2.0, 0.0, None), 4: (2.0, 0.65, None)}
    graph = _graph(places, [(1, 2), (2, 3), (3, 4)], [_box(5, 2.0, 1.15, half_x=0.3)])
    goal = object_goal(graph, 5, FreeSpace(graph, (0.0, 0.0, 0.4), CONFIG.place_link_radius_m), CONFIG)
    assert goal.position_m[:2] == (2.0, 0.65)
