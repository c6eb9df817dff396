"""Shared inputs: a small simulated home toured by the camera, and synthetic depth frames."""

from dataclasses import dataclass

import numpy as np
import pytest

from localnav_ros.scene_graph import Frame, PinholeCamera, SceneGraphBuilder, SceneGraphConfig
from localnav_ros.sim.graph_scoring import TourRecord, camera_pose, render_tour, tour_poses
from localnav_ros.vocab import load_labelspace

# A quarter-resolution ZED2i (640x360 / 2): the builder is resolution independent, tests stay fast.
SIM_CAMERA = PinholeCamera(320, 180, 131.0, 131.0, 160.0, 90.0)
SMALL_CAMERA = PinholeCamera(64, 48, 50.0, 50.0, 32.0, 24.0)
S = 1_000_000_000


@dataclass
class TouredHome:
    home: object
    builder: SceneGraphBuilder
    frames: list
    record: TourRecord


def tour(seed: int, rooms: int | None) -> TouredHome:
    from localnav_ros.sim.home import generate_home

    home = generate_home(seed, n_rooms=4)
    room_ids = [r.id for r in home.rooms][: rooms or len(home.rooms)]
    record = TourRecord(set())
    frames = list(render_tour(home, tour_poses(home, room_ids, step_m=0.6, spin_views=8), SIM_CAMERA, seed=seed, record=record))
    builder = SceneGraphBuilder(SceneGraphConfig(), load_labelspace())
    for frame in frames:
        builder.integrate(frame)
    return TouredHome(home, builder, frames, record)


@pytest.fixture(scope="session")
def explored_home() -> TouredHome:
    """A 4-room home with every room visited and looked around."""
    return tour(1, None)


@pytest.fixture(scope="session")
def half_explored_home() -> TouredHome:
    """The same kind of home with only its first room visited."""
    return tour(2, 1)


def wall_frame(stamp_ns: int, depth_m: float, x_m: float = 0.0, labels: np.ndarray | None = None,
               camera: PinholeCamera = SMALL_CAMERA) -> Frame:
    """A camera at (x_m, 0, 1 m) looking along +x at a flat wall depth_m ahead."""
    depth = np.full((camera.height, camera.width), depth_m, dtype=np.float32)
    return Frame(stamp_ns, depth, camera_pose(x_m, 0.0, 0.0, 1.0, 0.0), camera, labels)
