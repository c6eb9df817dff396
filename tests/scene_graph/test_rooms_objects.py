"""Places, rooms and objects on hand-made maps with known answers; ids kept across updates."""

import cv2
import numpy as np
import pytest

from localnav_ros.scene_graph import SceneGraphConfig
from localnav_ros.scene_graph.frontiers import door_cells
from localnav_ros.scene_graph.graph import connected_components
from localnav_ros.scene_graph.objects import ObjectCluster, ObjectTracker, extract_objects, footprint
from localnav_ros.scene_graph.places import FreeSpace2D, build_places
from localnav_ros.scene_graph.rooms import RoomTracker, segment_rooms
from localnav_ros.scene_graph.voxel_map import VoxelMap

RES = 0.05


def two_rooms(door: bool = True) -> FreeSpace2D:
    """Two 3 x 3 m rooms side by side (x 0-3 and 3.1-6.1 m), a 0.9 m door in the wall between."""
    occupied = np.zeros((int(6.3 / RES), int(3.2 / RES)), dtype=bool)
    occupied[:2, :] = occupied[-2:, :] = occupied[:, :2] = occupied[:, -2:] = True
    occupied[int(3.0 / RES) : int(3.1 / RES) + 1, :] = True
    if door:
        occupied[int(3.0 / RES) : int(3.1 / RES) + 1, int(1.1 / RES) : int(2.0 / RES)] = False
    free = ~occupied
    clearance = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * RES
    return FreeSpace2D(np.zeros(2, dtype=np.int64), RES, 0.0, free, occupied, clearance)


def rooms_of(space: FreeSpace2D) -> tuple[np.ndarray, np.ndarray]:
    config = SceneGraphConfig()
    places = build_places(space, config)
    return places.positions_m, segment_rooms(places, config)


def test_two_rooms_joined_by_a_door_are_two_rooms():
    positions, room = rooms_of(two_rooms())
    assert set(room.tolist()) == {0, 1}
    left, right = room[positions[:, 0] < 2.9], room[positions[:, 0] > 3.2]
    assert len(set(left.tolist())) == 1 and len(set(right.tolist())) == 1
    assert left[0] != right[0]


def test_a_wall_without_a_door_gives_two_rooms_not_joined():
    config = SceneGraphConfig()
    places = build_places(two_rooms(door=False), config)
    left = places.positions_m[:, 0] < 3.0
    crossing = left[places.edges[:, 0]] != left[places.edges[:, 1]]
    assert not crossing.any()
    assert len(set(segment_rooms(places, config).tolist())) == 2


def test_door_cells_lie_in_the_doorway_only():
    space = two_rooms()
    xy = space.cell_centers_m(np.argwhere(door_cells(space)))
    assert len(xy)
    assert np.all((xy[:, 0] > 2.9) & (xy[:, 0] < 3.2) & (xy[:, 1] > 1.0) & (xy[:, 1] < 2.1))


def test_room_ids_survive_a_new_segmentation_of_the_same_places():
    tracker = RoomTracker()
    place_ids = np.arange(10)
    first, _ = tracker.update(place_ids, np.array([0] * 5 + [1] * 5))
    second, deleted = tracker.update(place_ids, np.array([1] * 4 + [0] * 6))
    assert second[1] == first[0] and second[0] == first[1] and deleted == []


def test_connected_components_label_by_smallest_member():
    labels = connected_components(6, np.array([5, 1]), np.array([4, 2]))
    assert labels.tolist() == [0, 1, 1, 2, 3, 3]


def fill_blobs(blobs: list[tuple[tuple[int, int, int], tuple[int, int, int], int]]) -> VoxelMap:
    """A voxel map with occupied boxes of voxels (low, high exclusive, label)."""
    vmap = VoxelMap(SceneGraphConfig())
    vmap.logodds = np.zeros((80, 80, 40), dtype=np.int8)
    vmap.label = np.full_like(vmap.logodds, 255, dtype=np.uint8)
    vmap.votes = np.zeros_like(vmap.label)
    for low, high, label in blobs:
        box = tuple(slice(a, b) for a, b in zip(low, high))
        vmap.logodds[box], vmap.label[box], vmap.votes[box] = 5, label, 3
    return vmap


def objects_in(vmap: VoxelMap) -> list[ObjectCluster]:
    occupied = np.flatnonzero(vmap.logodds.reshape(-1) > 0)
    labels = vmap.label.reshape(-1)[occupied]
    return extract_objects(vmap, occupied, labels, frozenset({3, 5}), SceneGraphConfig())


def test_two_chairs_and_a_few_noisy_voxels_make_two_objects():
    chairs = [((10, 10, 0), (18, 18, 10), 3), ((40, 10, 0), (48, 18, 10), 3), ((60, 60, 5), (61, 62, 6), 3)]
    found = objects_in(fill_blobs(chairs))
    assert [c.category_id for c in found] == [3, 3]
    assert np.allclose(found[0].centroid_m, (0.7, 0.7, 0.25))
    assert np.allclose(found[0].bbox_min_m, (0.5, 0.5, 0.0)) and np.allclose(found[0].bbox_max_m, (0.9, 0.9, 0.5))


def test_a_chair_whose_seat_and_back_touch_only_diagonally_is_one_object():
    parts = [((10, 10, 0), (18, 18, 5), 3), ((18, 10, 5), (20, 18, 12), 3)]
    assert len(objects_in(fill_blobs(parts))) == 1


def test_parts_with_overlapping_boxes_merge_into_one_object():
    ell = [((10, 10, 0), (18, 12, 6), 3), ((10, 10, 0), (12, 20, 6), 3)]
    inside_its_box = [((14, 15, 2), (17, 18, 5), 3)]
    assert len(objects_in(fill_blobs(ell + inside_its_box))) == 1


def test_touching_objects_of_different_categories_stay_apart():
    found = objects_in(fill_blobs([((10, 10, 0), (20, 20, 8), 5), ((20, 10, 0), (26, 16, 10), 3)]))
    assert sorted(c.category_id for c in found) == [3, 5]


def test_the_footprint_of_a_sofa_at_an_angle_is_its_own_rectangle_not_the_axis_aligned_box():
    """A 0.9 x 1.8 m sofa turned 40 degrees: its axis-aligned box covers about twice its area."""
    u, v = np.meshgrid(np.arange(0.0, 0.9, RES / 2), np.arange(0.0, 1.8, RES / 2))
    angle = np.radians(40.0)
    x = 2.0 + u * np.cos(angle) - v * np.sin(angle)
    y = 1.0 + u * np.sin(angle) + v * np.cos(angle)
    ijk = np.unique(np.stack([np.floor(x / RES), np.floor(y / RES), np.zeros_like(x)], axis=-1).reshape(-1, 3), axis=0)
    corners = np.array(footprint(ijk.astype(np.int64), RES))
    sides = sorted(np.linalg.norm(corners - np.roll(corners, 1, axis=0), axis=1).round(2)[:2])
    assert sides[0] == pytest.approx(0.9, abs=0.1) and sides[1] == pytest.approx(1.8, abs=0.1)
    box = (ijk[:, :2].max(axis=0) + 1 - ijk[:, :2].min(axis=0)) * RES
    assert box.prod() > 1.8 * sides[0] * sides[1]


def cluster(category: int, keys: range, x_m: float) -> ObjectCluster:
    return ObjectCluster(category, np.array(list(keys), dtype=np.int64), (x_m, 0.0, 0.0), (0, 0, 0), (1, 1, 1), 1)


def test_tracked_objects_keep_ids_and_a_merge_keeps_the_larger_overlap():
    tracker = ObjectTracker()
    tracker.update([cluster(3, range(0, 100), 0.0), cluster(3, range(200, 230), 2.0), cluster(5, range(300, 350), 4.0)])
    assert sorted(tracker.objects) == [0, 1, 2]
    deleted = tracker.update([cluster(3, range(0, 230), 1.0), cluster(5, range(300, 360), 4.0)])
    assert sorted(tracker.objects) == [0, 2] and deleted == [1]
    tracker.update([cluster(3, range(0, 230), 1.0), cluster(5, range(300, 360), 4.0), cluster(3, range(900, 950), 9.0)])
    assert sorted(tracker.objects) == [0, 2, 3]
