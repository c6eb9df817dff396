"""Navigation grids: inflation, geodesics against hand-computed lengths, unreachable goals."""

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt
from scipy.sparse.csgraph import dijkstra

from localnav_ros.grid import GridError, NavGrid, distance_px, path_length_m, step_graph


def _grid(blocked: np.ndarray, radius_m: float = 0.0) -> NavGrid:
    return NavGrid.from_masks(np.ones_like(blocked), blocked, (0.0, 0.0), 0.1, robot_radius_m=radius_m)


def test_straight_geodesic_equals_the_euclidean_distance():
    g = _grid(np.zeros((50, 50), bool))
    assert g.geodesic_m((0.55, 0.55), (4.05, 2.55)) == pytest.approx(np.hypot(3.5, 2.0), abs=1e-6)


def test_geodesic_goes_around_a_wall_through_its_gap():
    blocked = np.zeros((60, 60), bool)
    blocked[:50, 30] = True  # wall at x = 3.0-3.1 m from y = 0 to 5 m; gap above
    g = _grid(blocked)
    start, goal = (1.05, 1.05), (5.05, 1.05)
    corner_a, corner_b = (2.95, 5.05), (3.15, 5.05)  # the free cell centres next to the wall's end
    expected = (
        np.hypot(corner_a[0] - start[0], corner_a[1] - start[1]) + 0.2 + np.hypot(goal[0] - corner_b[0], goal[1] - corner_b[1])
    )
    assert g.geodesic_m(start, goal) == pytest.approx(expected, abs=0.15)
    path = g.shortest_path(start, goal)
    assert path[0] == pytest.approx(start) and path[-1] == pytest.approx(goal)
    assert all(g.line_of_sight(a, b) for a, b in zip(path, path[1:]))


def test_inflation_keeps_the_robot_radius_from_obstacles():
    blocked = np.zeros((40, 40), bool)
    blocked[:, 20] = True
    g = _grid(blocked, radius_m=0.25)
    assert not g.is_free((2.05, 1.0)) and not g.is_free((1.85, 1.0)) and not g.is_free((2.25, 1.0))
    assert g.is_free((1.65, 1.0)) and g.is_free((2.45, 1.0))


def test_unreachable_goal_raises():
    blocked = np.zeros((40, 40), bool)
    blocked[:, 20] = True
    g = _grid(blocked)
    with pytest.raises(GridError, match="reachable"):
        g.shortest_path((0.5, 0.5), (3.5, 0.5))


def test_diagonal_steps_do_not_squeeze_between_touching_corners():
    blocked = np.zeros((20, 20), bool)
    blocked[:10, 10] = True
    blocked[10:, 11] = True  # two walls touching only at a corner
    blocked[10, 10] = False
    blocked[9, 11] = False
    g = _grid(blocked)
    with pytest.raises(GridError, match="reachable"):
        g.geodesic_m((0.5, 0.5), (1.8, 0.5))


def test_dijkstra_over_the_step_graph_gives_the_distance_field():
    """Both take the same steps: a wall with a gap, and corners that touch (no squeezing)."""
    blocked = np.zeros((40, 50), bool)
    blocked[:30, 20] = True
    blocked[10:, 35] = True
    blocked[5, 36], blocked[4, 37] = True, True
    g = _grid(blocked, radius_m=0.1)
    field = g.distance_field([(4.55, 0.55)])
    r, c = g.cell((4.55, 0.55))
    other = dijkstra(step_graph(g.free, g.resolution_m), indices=r * g.shape[1] + c).reshape(g.shape)
    assert np.array_equal(np.isfinite(field), np.isfinite(other)) and not np.isfinite(field).all()
    np.testing.assert_allclose(other[np.isfinite(other)], field[np.isfinite(field)], atol=1e-9)


def test_nearest_free_moves_a_point_out_of_an_obstacle():
    blocked = np.zeros((30, 30), bool)
    blocked[10:20, 10:20] = True
    g = _grid(blocked)
    x, y = g.nearest_free((1.45, 1.5))
    assert g.is_free((x, y)) and abs(y - 1.45) < 0.1 and (x < 1.0 or x > 2.0)


def test_path_length_of_a_polyline():
    assert path_length_m([(0, 0), (3, 4), (3, 5)]) == pytest.approx(6.0)
    assert path_length_m([(1, 1)]) == 0.0


def test_masks_of_different_shapes_are_rejected():
    with pytest.raises(GridError, match="differ"):
        NavGrid.from_masks(np.ones((3, 3), bool), np.zeros((4, 4), bool), (0, 0), 0.1)


def test_the_distance_transform_is_the_correctly_rounded_exact_distance():
    rng = np.random.default_rng(0)
    free = rng.random((300, 400)) > 0.02
    free[:, 0] = False  # cv2 and scipy both measure to a non-free cell, not to the image edge
    exact = distance_transform_edt(free).astype(np.float32)  # float64 sqrt of whole numbers, rounded once
    assert np.array_equal(distance_px(free), exact)
