"""Stable ids: the VLM sees the same ids when the source graph renumbers its nodes."""

from __future__ import annotations

from dataclasses import replace

from localnav_ros.prompting import StableIds, prompt_text
from localnav_ros.scene_graph.types import Frontier, ObjectNode, RoomNode, SceneGraph
from tests.prompting.scenes import box_object, fixed_graph


def renumbered(graph: SceneGraph, object_offset: int, room_offset: int, shift_m: float = 0.0) -> SceneGraph:
    """The same graph with every id moved (as Hydra does) and objects nudged by shift_m."""

    def room(r: int | None) -> int | None:
        return None if r is None else r + room_offset

    objects = {
        o.id + object_offset: replace(
            o,
            id=o.id + object_offset,
            room_id=room(o.room_id),
            position_m=(o.position_m[0] + shift_m, o.position_m[1], o.position_m[2]),
        )
        for o in graph.objects.values()
    }
    rooms = {r.id + room_offset: replace(r, id=r.id + room_offset) for r in graph.rooms.values()}
    return replace(
        graph,
        objects=objects,
        rooms=rooms,
        room_edges=[(a + room_offset, b + room_offset) for a, b in graph.room_edges],
        current_room_id=room(graph.current_room_id),
    )


def test_ids_of_a_stable_source_pass_through() -> None:
    ids = StableIds()
    first, mapping = ids.update(fixed_graph())
    assert sorted(first.objects) == [1, 2, 3, 5, 7] and sorted(first.rooms) == [0, 1]
    assert mapping.objects == {i: i for i in (1, 2, 3, 5, 7)}


def test_nodes_whose_ids_do_not_change_are_shared_not_copied() -> None:
    graph = fixed_graph()
    out, _ = StableIds().update(graph)
    assert out == graph
    assert all(out.objects[k] is o for k, o in graph.objects.items())
    assert all(out.places[k] is p for k, p in graph.places.items())


def test_a_renumbered_graph_keeps_every_id_and_the_prompt_text() -> None:
    ids = StableIds()
    before, _ = ids.update(fixed_graph())
    after, mapping = ids.update(renumbered(fixed_graph(), object_offset=100, room_offset=40, shift_m=0.2))
    assert sorted(after.objects) == sorted(before.objects)
    assert mapping.rooms == {40: 0, 41: 1}
    assert {o.id: o.room_id for o in after.objects.values()} == {o.id: o.room_id for o in before.objects.values()}
    assert after.current_room_id == 0 and after.room_edges == [(0, 1)]
    before_text = prompt_text(before, "a sofa").text
    assert prompt_text(replace(after, objects={k: replace(o, position_m=before.objects[k].position_m) for k, o in after.objects.items()}), "a sofa").text == before_text


def test_rooms_recreated_with_new_ids_match_by_shared_places() -> None:
    ids = StableIds()
    ids.update(fixed_graph())
    graph = fixed_graph()
    # Hydra recreates the rooms in the other order, with the centre of R(1) moved a lot.
    graph.rooms = {
        7: RoomNode(id=7, position_m=(4.0, 2.0, 0.0), label="living room", place_ids=(13, 14, 15)),
        8: RoomNode(id=8, position_m=(2.1, 2.0, 0.0), place_ids=(10, 11, 12, 16)),
    }
    graph.objects = {k: replace(o, room_id={0: 8, 1: 7}.get(o.room_id)) for k, o in graph.objects.items()}
    graph.current_room_id = 8
    graph.frontiers = {3: Frontier(id=3, position_m=(9.0, 2.0, 0.0), size_voxels=50, room_id=7)}
    after, mapping = ids.update(graph)
    assert mapping.rooms == {7: 1, 8: 0}
    assert after.current_room_id == 0 and after.frontiers[3].room_id == 1


def test_a_new_object_never_takes_the_id_of_one_that_left() -> None:
    ids = StableIds()
    ids.update(fixed_graph())
    graph = fixed_graph()
    del graph.objects[7]
    ids.update(graph)
    # A bed appears with source id 7 (Hydra reuses ids after a merge): it must not become 7.
    graph.objects[7] = box_object(7, "bed", (0.0, 6.0, 0.4), 0.8, None)
    after, mapping = ids.update(graph)
    assert mapping.objects[7] == 8
    assert after.objects[8].label == "bed" and 7 not in after.objects


def moved(obj: ObjectNode, dx_m: float, new_id: int) -> ObjectNode:
    """The object dx_m further along x, under another source id."""
    x, y, z = obj.position_m
    lo, hi = obj.bbox_min_m, obj.bbox_max_m
    return replace(obj, id=new_id, position_m=(x + dx_m, y, z), bbox_min_m=(lo[0] + dx_m, lo[1], lo[2]),
                   bbox_max_m=(hi[0] + dx_m, hi[1], hi[2]))


def test_an_object_that_moved_far_or_changed_label_is_a_new_object() -> None:
    ids = StableIds()
    ids.update(fixed_graph())
    graph = fixed_graph()
    del graph.objects[1]
    graph.objects[40] = moved(fixed_graph().objects[1], 3.0, 40)
    graph.objects[2] = replace(graph.objects[2], label="desk")
    _, mapping = ids.update(graph)
    assert mapping.objects[40] not in (1, 2) and mapping.objects[2] not in (1, 2)
    assert len(set(mapping.objects.values())) == len(mapping.objects)


def test_an_object_keeping_its_source_id_and_label_keeps_its_id_however_far_it_moved() -> None:
    ids = StableIds()
    ids.update(fixed_graph())
    graph = fixed_graph()
    graph.objects[1] = moved(graph.objects[1], 3.0, 1)  # a merge shifted the chair's centroid
    _, mapping = ids.update(graph)
    assert mapping.objects[1] == 1


def test_two_objects_of_one_label_swap_source_ids_but_keep_their_stable_ids() -> None:
    a = ObjectNode(1, "chair", (0.0, 0.0, 0.4), (-0.2, -0.2, 0.2), (0.2, 0.2, 0.6))
    b = ObjectNode(2, "chair", (1.0, 0.0, 0.4), (0.8, -0.2, 0.2), (1.2, 0.2, 0.6))
    ids = StableIds()
    ids.update(SceneGraph(objects={1: a, 2: b}))
    after, _ = ids.update(SceneGraph(objects={1: replace(b, id=1), 2: replace(a, id=2)}))
    assert after.objects[1].position_m == (0.0, 0.0, 0.4) and after.objects[2].position_m == (1.0, 0.0, 0.4)


def test_reset_forgets_the_ids() -> None:
    ids = StableIds()
    ids.update(fixed_graph())
    ids.reset()
    _, mapping = ids.update(renumbered(fixed_graph(), 100, 40))
    assert mapping.rooms == {40: 40, 41: 41}
