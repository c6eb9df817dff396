"""Procedural homes: determinism, valid layouts, reachable objects, unique attribute goals."""

import numpy as np
import pytest

from localnav_ros.sim import SimError, generate_home
from localnav_ros.sim.priors import ATTR_AT_TABLE, ATTR_PERSON_ON_CHAIR
from localnav_ros.sim.routes import home_grid
from localnav_ros.vocab import load_labelspace


def _connected(n_nodes: list[int], edges: list[tuple[int, int]]) -> bool:
    seen, todo = {n_nodes[0]}, [n_nodes[0]]
    while todo:
        a = todo.pop()
        for x, y in edges:
            for u, v in ((x, y), (y, x)):
                if u == a and v not in seen:
                    seen.add(v)
                    todo.append(v)
    return seen == set(n_nodes)


def test_same_seed_gives_an_identical_home():
    a, b = generate_home(3), generate_home(3)
    assert a.objects == b.objects and a.rooms == b.rooms and a.doors == b.doors
    assert np.array_equal(a.vertices_m, b.vertices_m) and np.array_equal(a.triangle_instance, b.triangle_instance)


def test_different_seeds_give_different_homes(homes):
    assert len({(len(h.rooms), len(h.objects), h.vertices_m.shape) for h in homes}) > 1


def test_homes_have_4_to_9_rooms_and_10_to_40_objects(homes):
    for h in homes:
        assert 4 <= len(h.rooms) <= 9
        assert 10 <= len(h.objects) <= 40
        assert len(h.triangles) < 6000


def test_object_categories_are_label_space_indices_of_their_labels(homes):
    ls = load_labelspace()
    for h in homes:
        for o in h.objects:
            assert ls.name(o.category_id) == o.label
            assert o.category_id in ls.object_labels


def test_several_instances_of_some_category_in_every_home(homes):
    for h in homes:
        labels = [o.label for o in h.objects]
        assert max(labels.count(x) for x in set(labels)) >= 2


def test_doors_connect_all_rooms_of_a_floor(homes, two_floor_home):
    for h in [*homes, two_floor_home]:
        for f in range(h.n_floors):
            ids = [r.id for r in h.rooms if r.floor == f]
            assert _connected(ids, [d.room_ids for d in h.doors if d.room_ids[0] in ids])


def test_every_door_lies_on_the_boundary_of_both_its_rooms(homes):
    for h in homes:
        for d in h.doors:
            for rid in d.room_ids:
                r = h.room(rid)
                x, y = d.position_m[:2]
                on_x = min(abs(x - r.min_xy_m[0]), abs(x - r.max_xy_m[0])) < 1e-6 and r.min_xy_m[1] < y < r.max_xy_m[1]
                on_y = min(abs(y - r.min_xy_m[1]), abs(y - r.max_xy_m[1])) < 1e-6 and r.min_xy_m[0] < x < r.max_xy_m[0]
                assert on_x or on_y


def test_every_object_is_reachable_within_one_metre_from_every_door(homes):
    for h in homes:
        grid = home_grid(h)
        field = grid.distance_field([h.doors[0].position_m[:2]])
        rows, cols = np.nonzero(np.isfinite(field))
        x = grid.origin_xy_m[0] + (cols + 0.5) * grid.resolution_m
        y = grid.origin_xy_m[1] + (rows + 0.5) * grid.resolution_m
        for d in h.doors:
            assert grid.is_free(d.position_m[:2]) and np.isfinite(field[grid.cell(d.position_m[:2])])
        for o in h.objects:
            dx = np.maximum(np.maximum(o.bbox_min_m[0] - x, x - o.bbox_max_m[0]), 0)
            dy = np.maximum(np.maximum(o.bbox_min_m[1] - y, y - o.bbox_max_m[1]), 0)
            assert np.hypot(dx, dy).min() <= 1.0, f"{o.label} {o.id} of home {h.seed} is out of reach"


def test_objects_lie_inside_their_room(homes):
    for h in homes:
        for o in h.objects:
            r = h.room(o.room_id)
            assert r.min_xy_m[0] <= o.position_m[0] <= r.max_xy_m[0] and r.min_xy_m[1] <= o.position_m[1] <= r.max_xy_m[1]
            assert h.room_at(o.position_m[:2], r.floor) == r


def test_triangles_carry_the_ids_of_existing_objects(homes):
    for h in homes:
        ids = {o.id for o in h.objects}
        assert set(np.unique(h.triangle_instance)) == ids | {0}
        assert h.triangles.max() < len(h.vertices_m)


def test_required_sitting_person_is_the_only_answer_to_its_goal():
    h = generate_home(7, required=("chair with a person sitting on it", "piano", "bathtub"))
    assert len([o for o in h.objects if o.label == "chair" and ATTR_PERSON_ON_CHAIR in o.attributes]) == 1
    assert len([o for o in h.objects if o.label == "person" and ATTR_AT_TABLE in o.attributes]) == 1
    assert {"piano", "bathtub"} <= {o.label for o in h.objects}
    assert len([o for o in h.objects if o.label == "chair"]) >= 2


def test_two_floor_home_has_reachable_stair_ends_on_both_floors(two_floor_home):
    h = two_floor_home
    assert h.n_floors == 2 and len(h.stairs) == 1
    s = h.stairs[0]
    for floor, end in ((0, s.bottom_xy_m), (1, s.top_xy_m)):
        grid = home_grid(h, floor=floor)
        door = next(d for d in h.doors if h.room(d.room_ids[0]).floor == floor)
        assert grid.is_free(end)
        assert np.isfinite(grid.geodesic_m(end, door.position_m[:2]))
    assert {h.room(r).floor for r in s.room_ids} == {0, 1}
    assert s.length_m > 3.0


def test_bad_arguments_raise_with_the_remedy():
    with pytest.raises(SimError, match="outside 4-9"):
        generate_home(0, n_rooms=12)
    with pytest.raises(SimError, match="unicorn"):
        generate_home(0, required=("unicorn",))
    with pytest.raises(SimError, match="negative"):
        generate_home(-1)
