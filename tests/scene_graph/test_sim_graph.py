"""Objects, rooms and frontiers from simulated tours, scored against the home's ground truth."""

import dataclasses
import math

import numpy as np
import pytest

from localnav_ros.navigator.goals import FreeSpace
from localnav_ros.scene_graph import SceneGraphBuilder, SceneGraphConfig, from_dsg_bytes, to_dsg_bytes
from localnav_ros.sim.graph_scoring import render_tour, score, tour_poses
from localnav_ros.sim.home import generate_home
from localnav_ros.vocab import load_labelspace

from .conftest import SIM_CAMERA


def test_explored_home_objects_meet_the_recall_precision_and_centroid_targets(explored_home):
    graph = explored_home.builder.update(1)
    accuracy = score(graph, explored_home.home, explored_home.record.seen_object_ids)
    assert accuracy.object_recall >= 0.9
    assert accuracy.object_precision >= 0.9
    assert accuracy.median_centroid_error_m < 0.2


def test_explored_home_rooms_match_the_truth(explored_home):
    graph = explored_home.builder.update(1)
    accuracy = score(graph, explored_home.home, explored_home.record.seen_object_ids)
    assert accuracy.rooms_true == len(explored_home.home.rooms)
    assert abs(accuracy.rooms_predicted - accuracy.rooms_true) <= 1
    assert accuracy.place_room_accuracy >= 0.85
    assert all(o.room_id in graph.rooms for o in graph.objects.values() if o.room_id is not None)


def test_every_doorway_into_unexplored_space_has_a_frontier(half_explored_home):
    graph = half_explored_home.builder.update(1)
    accuracy = score(graph, half_explored_home.home, half_explored_home.record.seen_object_ids)
    assert accuracy.doors_to_unexplored >= 1
    assert accuracy.doors_with_frontier == accuracy.doors_to_unexplored
    assert all(f.size_voxels >= 45 for f in graph.frontiers.values())
    assert any(f.near_door for f in graph.frontiers.values())


def test_a_fully_explored_home_has_few_frontiers_left(explored_home, half_explored_home):
    explored = explored_home.builder.update(1)
    half = half_explored_home.builder.update(1)
    assert sum(f.size_voxels for f in explored.frontiers.values()) < sum(f.size_voxels for f in half.frontiers.values())


def test_ids_stay_stable_across_updates_and_revisits(explored_home):
    builder = explored_home.builder
    first = builder.update(1)
    second = builder.update(2)
    assert first.objects.keys() == second.objects.keys() and first.rooms.keys() == second.rooms.keys()
    assert first.frontiers.keys() == second.frontiers.keys()
    revisit = SceneGraphBuilder(SceneGraphConfig(), load_labelspace())
    half = len(explored_home.frames) // 2
    for frame in explored_home.frames[:half]:
        revisit.integrate(frame)
    early = revisit.update(1)
    for frame in explored_home.frames[half:]:
        revisit.integrate(frame)
    late = revisit.update(2)
    kept = [i for i, o in early.objects.items() if i in late.objects and late.objects[i].label == o.label]
    assert len(kept) >= 0.8 * len(early.objects)


def test_the_agent_is_in_the_room_of_its_last_pose(explored_home):
    graph = explored_home.builder.update(1)
    x, y, _ = graph.agent_position_m
    nearest = min(graph.places.values(), key=lambda p: np.hypot(p.position_m[0] - x, p.position_m[1] - y))
    assert graph.current_room_id is not None and graph.current_room_id == nearest.room_id


def _as_lists(graph) -> dict:
    """Every field of graph, dicts as lists of their items: equal values in equal orders."""
    return {f.name: list(v.items()) if isinstance(v := getattr(graph, f.name), dict) else v
            for f in dataclasses.fields(graph)}


def test_built_graphs_decode_to_themselves_orders_included(explored_home, half_explored_home):
    """What lets to_dsg_bytes(share=True) hand the builder's graph to consumers in its process."""
    growing = SceneGraphBuilder(SceneGraphConfig(), load_labelspace())
    graphs = [explored_home.builder.update(1), half_explored_home.builder.update(2)]
    for k, frame in enumerate(half_explored_home.frames):
        growing.integrate(frame)
        if k % 15 == 14:
            graphs.append(growing.update(frame.stamp_ns))
    assert all(g.frontiers for g in graphs[1:]) and all(g.objects and g.rooms for g in graphs[2:])
    for graph in graphs:
        for labelspace in (None, load_labelspace()):
            assert _as_lists(from_dsg_bytes(to_dsg_bytes(graph), labelspace)) == _as_lists(graph)


def test_a_shared_payload_is_decoded_only_for_a_label_space_that_names_its_objects_otherwise(explored_home):
    graph = explored_home.builder.update(3)
    assert from_dsg_bytes(to_dsg_bytes(graph, share=True), load_labelspace()) is graph
    assert from_dsg_bytes(to_dsg_bytes(graph, share=True)) is graph
    renamed = dataclasses.replace(load_labelspace(), names={})  # every category becomes label_<id>
    decoded = from_dsg_bytes(to_dsg_bytes(graph, share=True), renamed)
    assert decoded is not graph and {o.label for o in decoded.objects.values()} == {
        f"label_{o.category_id}" for o in graph.objects.values()}


def test_the_same_frames_give_byte_identical_graphs(explored_home):
    payloads = []
    for _ in range(2):
        builder = SceneGraphBuilder(SceneGraphConfig(), load_labelspace())
        for frame in explored_home.frames[:20]:
            builder.integrate(frame)
        payloads.append(to_dsg_bytes(builder.update(7)))
    assert payloads[0] == payloads[1]


def test_a_map_frame_tilted_with_the_camera_shows_as_floor_tilt(half_explored_home):
    """The builder measures how far the floor leans in its map frame: level odometry gives about 0,
    a frame that kept the hand-held camera's 0.08 rad pitch gives 4.6 degrees (the node warns)."""
    half_explored_home.builder.update(1)
    level = half_explored_home.builder.floor_tilt_rad
    c, s = math.cos(0.08), math.sin(0.08)
    tilt = np.eye(4)
    tilt[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    builder = SceneGraphBuilder(SceneGraphConfig(), load_labelspace())
    for frame in half_explored_home.frames:
        builder.integrate(dataclasses.replace(frame, T_map_optical=tilt @ frame.T_map_optical))
    builder.update(1)
    assert level is not None and math.degrees(level) < 0.5
    assert builder.floor_tilt_rad is not None and abs(math.degrees(builder.floor_tilt_rad) - 4.58) < 0.5


@pytest.mark.parametrize("radius_m, joined", [(SceneGraphConfig().traversed_radius_m, True), (0.2, False)])
def test_a_hand_held_camera_standing_at_the_start_joins_the_floor_it_sees(radius_m, joined):
    """A camera at 1.5 m, 0.08 rad down, first sees the obstacle band 0.37 m ahead. The column carved
    under it must reach that far, or the place it stands on is an island: from the first frame the
    navigator could reach nothing (explore() unreachable, no frontier). The default does, in every room."""
    home = generate_home(1, n_rooms=4)
    for room in home.rooms:
        pose = tour_poses(home, [room.id], spin_views=1, height_m=1.5, pitch_down_rad=0.08)[0]
        builder = SceneGraphBuilder(SceneGraphConfig(traversed_radius_m=radius_m), load_labelspace())
        builder.integrate(next(iter(render_tour(home, [pose], SIM_CAMERA, seed=1))))
        graph = builder.update(1)
        reachable = FreeSpace(graph, tuple(pose[:3, 3]), 1.5).path_to_place_m
        assert (len(reachable) > 0.9 * len(graph.places)) == joined, (room.id, len(reachable), len(graph.places))


def test_a_camera_standing_still_reuses_the_extraction_and_gets_the_full_extractions_graph(half_explored_home):
    builder = SceneGraphBuilder(SceneGraphConfig(), load_labelspace())
    for frame in half_explored_home.frames:
        builder.integrate(frame)
    last = half_explored_home.frames[-1]
    first = builder.update(last.stamp_ns)
    reused = 0
    for k in range(1, 13):  # the same frame again: log-odds and votes move, mostly within their signs
        builder.integrate(dataclasses.replace(last, stamp_ns=last.stamp_ns + k))
        graph = builder.update(last.stamp_ns + k)
        reused += "reused" in builder.stage_ms
        extracted = builder.update(last.stamp_ns + k, reuse=False)
        assert graph.objects == extracted.objects and to_dsg_bytes(graph) == to_dsg_bytes(extracted)
    assert reused >= 6
    assert graph.objects.keys() == first.objects.keys()
    assert any(graph.objects[i].observations > o.observations for i, o in first.objects.items())
