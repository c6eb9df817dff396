"""Loaders: a real habitat test stage, an HM3D-format semantic scene and habitat-lab episode files."""

import gzip
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from localnav_ros.sim import ZED2I_640X360, Renderer, SimError
from localnav_ros.sim.agents import BodyPose, camera_pose
from localnav_ros.sim.loaders import (
    grid_from_mesh,
    habitat_rotation_to_yaw,
    habitat_to_map,
    load_habitat_episodes,
    load_hm3d_semantic,
    load_mesh_scene,
    read_hm3d_semantic_txt,
)

SIMPLE_ROOM = Path("habitat_simple_room/data/test_assets/scenes/simple_room.glb")


def _write_glb(path: Path, vertices: np.ndarray, colours: np.ndarray, triangles: np.ndarray) -> None:
    """A minimal glTF 2.0 binary: one primitive with POSITION, COLOR_0 and indices."""
    v, c, t = (np.asarray(vertices, np.float32), np.asarray(colours, np.float32), np.asarray(triangles, np.uint32).ravel())
    blobs = [v.tobytes(), c.tobytes(), t.tobytes()]
    offsets = np.cumsum([0] + [len(b) for b in blobs])
    gltf = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 1}, "indices": 2}]}],
        "buffers": [{"byteLength": int(offsets[-1])}],
        "bufferViews": [{"buffer": 0, "byteOffset": int(offsets[i]), "byteLength": len(b)} for i, b in enumerate(blobs)],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": len(v),
                "type": "VEC3",
                "min": v.min(0).tolist(),
                "max": v.max(0).tolist(),
            },
            {"bufferView": 1, "componentType": 5126, "count": len(c), "type": "VEC3"},
            {"bufferView": 2, "componentType": 5125, "count": len(t), "type": "SCALAR"},
        ],
    }
    js = json.dumps(gltf).encode()
    js += b" " * (-len(js) % 4)
    binary = b"".join(blobs)
    binary += b"\0" * (-len(binary) % 4)
    header = struct.pack("<III", 0x46546C67, 2, 28 + len(js) + len(binary))
    path.write_bytes(header + struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(binary), 0x004E4942) + binary)


def _box_habitat(lo_map, hi_map):
    """Vertices (habitat frame) and outward-wound triangles of a map-frame box."""
    from localnav_ros.sim.boxes import Box, boxes_to_mesh

    v, t, _, _ = boxes_to_mesh([Box(lo_map, hi_map, 0, 0)])
    habitat = np.asarray(v, float) @ np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]).T  # inverse of habitat_to_map
    return habitat, t


@pytest.fixture
def hm3d_scene(tmp_path: Path) -> Path:
    chair_v, chair_t = _box_habitat((2.0, -0.3, 0.0), (2.5, 0.3, 0.9))
    wall_v, wall_t = _box_habitat((4.0, -3.0, 0.0), (4.1, 3.0, 2.5))
    v = np.vstack([chair_v, wall_v])
    t = np.vstack([chair_t, wall_t + len(chair_v)])
    colours = np.vstack([np.tile([[1.0, 0.0, 0.0]], (8, 1)), np.tile([[0.0, 0.0, 1.0]], (8, 1))])
    _write_glb(tmp_path / "tiny.semantic.glb", v, colours, t)
    (tmp_path / "tiny.semantic.txt").write_text('HM3D Semantic Annotations\n7,FF0000,"chair",2\n3,0000FF,"wall",2\n')
    return tmp_path / "tiny.semantic.glb"


def test_habitat_points_turn_y_up_into_z_up():
    assert np.allclose(habitat_to_map([[1.0, 2.0, 3.0]]), [[1.0, -3.0, 2.0]])


def test_habitat_rotation_about_up_becomes_a_yaw():
    assert habitat_rotation_to_yaw([0.0, 0.0, 0.0, 1.0]) == pytest.approx(math.pi / 2)  # habitat -z = map +y
    theta = 0.7
    assert habitat_rotation_to_yaw([0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)]) == pytest.approx(math.pi / 2 + theta)


def test_real_habitat_stage_loads_z_up_and_renders(realdata):
    home = load_mesh_scene(realdata / SIMPLE_ROOM)  # its stage_config.json says up = +z
    z = home.vertices_m[:, 2]
    assert z.min() == pytest.approx(-0.06, abs=0.01) and z.max() == pytest.approx(2.15, abs=0.01)
    frame = Renderer(home, ZED2I_640X360).render(camera_pose(BodyPose(-3.0, -3.0, math.pi / 4, 0.15), 1.0))
    assert np.isfinite(frame.depth_m).mean() > 0.3


def test_real_habitat_stage_grid_blocks_its_boxes_and_frees_its_floor(realdata):
    grid = grid_from_mesh(load_mesh_scene(realdata / SIMPLE_ROOM))
    assert grid.is_free((-3.0, 3.0)) and grid.is_free((3.0, 3.0))
    assert not grid.is_free((2.37, -1.39))  # inside the 2 m cube
    assert not grid.is_free((0.25, 0.25))  # under the table
    assert np.isfinite(grid.geodesic_m((-3.0, 3.0), (3.0, -3.5)))


def test_hm3d_semantic_scene_gives_objects_in_the_map_frame(hm3d_scene):
    home = load_hm3d_semantic(hm3d_scene)
    assert [(o.id, o.label) for o in home.objects] == [(7, "chair")]
    chair = home.objects[0]
    assert np.allclose(chair.bbox_min_m, (2.0, -0.3, 0.0)) and np.allclose(chair.bbox_max_m, (2.5, 0.3, 0.9))
    assert [r.id for r in home.rooms] == [3] and chair.room_id == 3
    assert set(np.unique(home.triangle_instance)) == {0, 7}


def test_hm3d_semantic_scene_renders_its_labels(hm3d_scene):
    home = load_hm3d_semantic(hm3d_scene)
    frame = Renderer(home, ZED2I_640X360).render(camera_pose(BodyPose(0.0, 0.0, 0.0), 0.45))
    assert frame.instance[180, 320] == 7 and frame.depth_m[180, 320] == pytest.approx(2.0, abs=1e-4)
    assert frame.instance[180, 180] == 0 and frame.category[180, 180] == 1  # the wall
    assert frame.depth_m[180, 180] == pytest.approx(4.0, abs=1e-4)


def test_a_bad_semantic_txt_is_rejected(tmp_path: Path):
    (tmp_path / "a.txt").write_text("something else\n")
    with pytest.raises(SimError, match="HM3D Semantic Annotations"):
        read_hm3d_semantic_txt(tmp_path / "a.txt")
    (tmp_path / "b.txt").write_text("HM3D Semantic Annotations\nx,FF0000\n")
    with pytest.raises(SimError, match="line 2"):
        read_hm3d_semantic_txt(tmp_path / "b.txt")


def _episode_file(tmp_path: Path) -> Path:
    data = {
        "episodes": [
            {
                "episode_id": "0",
                "scene_id": "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb",
                "start_position": [1.0, 0.1, -2.0],
                "start_rotation": [0.0, 0.0, 0.0, 1.0],
                "object_category": "chair",
                "info": {"geodesic_distance": 4.5},
            },
            {
                "episode_id": "1",
                "scene_id": "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb",
                "start_position": [0.0, 0.1, 0.0],
                "start_rotation": [0.0, 0.7071068, 0.0, 0.7071068],
                "object_category": "sofa",
                "info": {"geodesic_distance": 2.0},
            },
        ],
        "goals_by_category": {
            "TEEsavR23oF.basis.glb_chair": [
                {
                    "object_id": 12,
                    "object_category": "chair",
                    "position": [3.0, 0.5, -4.0],
                    "view_points": [{"agent_state": {"position": [3.0, 0.1, -3.0], "rotation": [0, 0, 0, 1]}, "iou": 0.2}],
                }
            ],
            "TEEsavR23oF.basis.glb_sofa": [
                {"object_id": 40, "object_category": "sofa", "position": [-1.0, 0.4, 1.0], "view_points": []}
            ],
        },
    }
    path = tmp_path / "val.json.gz"
    path.write_bytes(gzip.compress(json.dumps(data).encode()))
    return path


def test_habitat_episode_file_loads_in_the_map_frame(tmp_path: Path):
    eps = load_habitat_episodes(_episode_file(tmp_path))
    assert [e.episode_id for e in eps] == ["0", "1"]
    first = eps[0]
    assert (first.start.x_m, first.start.y_m, first.start.z_m) == pytest.approx((1.0, 2.0, 0.1))
    assert first.start.yaw_rad == pytest.approx(math.pi / 2) and first.geodesic_m == 4.5
    assert first.goals[0].object_id == 12 and first.goals[0].position_m == pytest.approx((3.0, 4.0, 0.5))
    assert first.goals[0].view_points_m[0] == pytest.approx((3.0, 3.0, 0.1))
    assert eps[1].object_category == "sofa" and eps[1].start.yaw_rad == pytest.approx(math.pi)


def test_an_episode_missing_a_field_is_rejected(tmp_path: Path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"episodes": [{"episode_id": "9", "scene_id": "x.glb"}]}))
    with pytest.raises(SimError, match="episode 9"):
        load_habitat_episodes(path)
