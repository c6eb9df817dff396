"""The ray-cast renderer: depth of known surfaces, labels at known pixels, back-projection."""

import numpy as np
import pytest

from localnav_ros.geometry import R_BODY_OPTICAL, invert, make_transform
from localnav_ros.sim import ZED2I_640X360, Box, Home, Renderer, SimError, SimObject
from localnav_ros.sim.boxes import boxes_to_mesh
from localnav_ros.sim.routes import home_grid


def _pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return make_transform(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ R_BODY_OPTICAL, (x, y, z))


def _wall_home() -> Home:
    """A wall 4 m in front of the origin (facing -x) and a 'chair' box between."""
    boxes = [Box((4.0, -5.0, 0.0), (4.1, 5.0, 3.0), 0, 1), Box((2.0, -0.25, 1.25), (2.5, 0.25, 1.75), 1, 3)]
    v, t, inst, cat = boxes_to_mesh(boxes)
    chair = SimObject(1, "chair", 3, (2.25, 0.0, 1.5), (2.0, -0.25, 1.25), (2.5, 0.25, 1.75), 1, ("red",))
    return Home(0, (), (), (chair,), 3.0, v, t, inst, cat, tuple(boxes))


@pytest.fixture(scope="module")
def wall_frame():
    return Renderer(_wall_home(), ZED2I_640X360).render(_pose(0.0, 0.0, 1.5, 0.0))


def test_depth_of_a_wall_is_its_distance_along_the_optical_axis(wall_frame):
    d = wall_frame.depth_m
    assert d.dtype == np.float32 and d.shape == (360, 640)
    assert d[180, 20] == pytest.approx(4.0, abs=1e-4)  # far off-axis: still z-depth, not ray length
    assert d[100, 620] == pytest.approx(4.0, abs=1e-4)


def test_labels_at_the_pixels_of_a_known_box(wall_frame):
    assert wall_frame.instance[180, 320] == 1 and wall_frame.category[180, 320] == 3
    assert wall_frame.depth_m[180, 320] == pytest.approx(2.0, abs=1e-4)
    u_edge = 320 + 262.0 * 0.25 / 2.0  # the box's side edge at z = 2 m
    assert wall_frame.instance[180, int(u_edge) - 2] == 1 and wall_frame.instance[180, int(u_edge) + 2] == 0
    assert wall_frame.category[180, int(u_edge) + 2] == 1


def test_rgb_shows_the_objects_colour_attribute_apart_from_the_wall(wall_frame):
    chair, wall = wall_frame.rgb[180, 320].astype(int), wall_frame.rgb[180, 20].astype(int)
    assert chair[0] > chair[1] + 50  # red
    assert np.abs(chair - wall).sum() > 100


def test_rays_that_hit_nothing_are_infinite_and_unlabelled():
    frame = Renderer(_wall_home(), ZED2I_640X360).render(_pose(0.0, 0.0, 1.5, np.pi))
    assert np.isposinf(frame.depth_m).all() and not frame.instance.any() and not frame.category.any()
    assert not frame.rgb.any()


def test_labelled_pixels_back_project_into_their_objects_box(homes):
    h = homes[1]
    grid = home_grid(h)
    renderer = Renderer(h, ZED2I_640X360)
    K = ZED2I_640X360
    checked = 0
    for o in h.objects[:12]:
        x, y = grid.nearest_free((o.position_m[0] + 1.2, o.position_m[1]))
        yaw = np.arctan2(o.position_m[1] - y, o.position_m[0] - x)
        T = _pose(x, y, 1.2, yaw)
        f = renderer.render(T)
        v, u = np.nonzero(f.instance == o.id)
        if len(u) == 0:
            continue
        z = f.depth_m[v, u].astype(float)
        pts = np.stack([(u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z], 1) @ T[:3, :3].T + T[:3, 3]
        assert (pts >= np.array(o.bbox_min_m) - 0.01).all() and (pts <= np.array(o.bbox_max_m) + 0.01).all()
        checked += 1
    assert checked >= 6


def test_a_bad_pose_is_rejected():
    with pytest.raises(SimError, match="4x4"):
        Renderer(_wall_home(), ZED2I_640X360).render(np.eye(3))


def test_inverse_pose_round_trip_is_identity():
    T = _pose(1.0, 2.0, 1.5, 0.3)
    assert np.allclose(invert(T) @ T, np.eye(4))


def test_subsampled_casting_matches_a_ray_per_pixel(homes):
    h = homes[3]
    grid = home_grid(h)
    exact, fast = Renderer(h, ZED2I_640X360, subsample=1), Renderer(h, ZED2I_640X360)
    for o in h.objects[:4]:
        x, y = grid.nearest_free((o.position_m[0] - 1.5, o.position_m[1] + 0.5))
        T = _pose(x, y, 1.4, np.arctan2(o.position_m[1] - y, o.position_m[0] - x))
        e, f = exact.render(T), fast.render(T)
        same = e.instance == f.instance
        assert same.mean() > 0.998
        assert np.array_equal(np.isfinite(e.depth_m[same]), np.isfinite(f.depth_m[same]))
        ok = same & np.isfinite(e.depth_m)
        assert np.abs(e.depth_m[ok] - f.depth_m[ok]).max() < 1e-3
        assert (e.rgb[same] == f.rgb[same]).mean() > 0.99


def test_subsample_below_one_is_rejected():
    with pytest.raises(SimError, match="subsample=0"):
        Renderer(_wall_home(), ZED2I_640X360, subsample=0)


def test_an_unchanged_pose_returns_the_previous_frame_read_only():
    renderer = Renderer(_wall_home(), ZED2I_640X360)
    pose = _pose(0.0, 0.0, 1.5, 0.0)
    first = renderer.render(pose)
    assert renderer.render(pose.copy()) is first
    assert not any(a.flags.writeable for a in (first.rgb, first.depth_m, first.instance, first.category))
    with pytest.raises(ValueError, match="read-only"):
        first.depth_m[0, 0] = 1.0


def test_a_new_pose_renders_anew_as_a_fresh_renderer_would():
    renderer = Renderer(_wall_home(), ZED2I_640X360)
    renderer.render(_pose(0.0, 0.0, 1.5, 0.0))
    moved = renderer.render(_pose(0.5, 0.0, 1.5, 0.2))
    fresh = Renderer(_wall_home(), ZED2I_640X360).render(_pose(0.5, 0.0, 1.5, 0.2))
    for name in ("rgb", "depth_m", "instance", "category"):
        assert getattr(moved, name).tobytes() == getattr(fresh, name).tobytes()
