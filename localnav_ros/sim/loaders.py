"""Scenes and episodes from files: triangle meshes, HM3D semantic scenes, habitat-lab episode sets.

Habitat (and glTF) is y-up with -z forward; our map frame is z-up. Every conversion goes through
habitat_to_map / habitat_rotation_to_yaw, so the axis change lives in one place.
"""

from __future__ import annotations

import gzip
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from localnav_ros.geometry import quat_to_matrix
from localnav_ros.grid import NavGrid
from localnav_ros.sim.agents import BodyPose
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home, SimObject, SimRoom
from localnav_ros.vocab import LabelSpace, load_labelspace

# Rotation taking habitat coordinates (x right, y up, z backward) to map coordinates (z up).
R_MAP_HABITAT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
HM3D_TXT_HEADER = "HM3D Semantic Annotations"
STRUCTURE_NAMES = frozenset({"wall", "floor", "ceiling", "stairs", "door", "window", "column", "beam", "railing"})
SYNONYMS = {
    "couch": "sofa",
    "tv": "tv_monitor",
    "television": "tv_monitor",
    "potted_plant": "plant",
    "fridge": "refrigerator",
    "dresser": "chest_of_drawers",
    "tub": "bathtub",
    "lamp": "lighting",
    "desk": "table",
}


def habitat_to_map(points: np.ndarray | list) -> np.ndarray:
    """(N, 3) habitat (y-up) points as map-frame (z-up) points: (x, y, z) -> (x, -z, y)."""
    return np.asarray(points, dtype=float).reshape(-1, 3) @ R_MAP_HABITAT.T


def habitat_rotation_to_yaw(q_xyzw: list[float] | tuple[float, ...]) -> float:
    """Map-frame heading of a habitat agent rotation (x, y, z, w); habitat agents look along -z."""
    forward = R_MAP_HABITAT @ quat_to_matrix(q_xyzw) @ np.array([0.0, 0.0, -1.0])
    return float(math.atan2(forward[1], forward[0]))


def _up_axis(path: Path, up_axis: str | None) -> str:
    if up_axis is not None:
        if up_axis not in ("y", "z"):
            raise SimError(f"up_axis {up_axis!r} must be 'y' (habitat, glTF) or 'z'")
        return up_axis
    stem = path.name.split(".")[0]
    config = path.with_name(f"{stem}.stage_config.json")
    if config.is_file():
        up = json.loads(config.read_text()).get("up", [0, 1, 0])
        return "z" if [float(v) for v in up] == [0.0, 0.0, 1.0] else "y"
    return "y" if path.suffix.lower() in (".glb", ".gltf") else "z"


def _read_mesh(path: Path, up_axis: str | None):
    import open3d as o3d

    if not path.is_file():
        raise SimError(f"scene file {path} does not exist")
    mesh = o3d.io.read_triangle_mesh(str(path), enable_post_processing=False)
    if len(mesh.triangles) == 0:
        raise SimError(f"{path} holds no triangles (open3d could not read it); use glTF/GLB, PLY or OBJ")
    v = np.asarray(mesh.vertices, dtype=float)
    if _up_axis(path, up_axis) == "y":
        v = habitat_to_map(v)
    return mesh, v.astype(np.float32), np.asarray(mesh.triangles, dtype=np.int32)


def load_mesh_scene(path: Path | str, *, up_axis: str | None = None, labelspace: LabelSpace | None = None) -> Home:
    """A triangle-mesh scene (glTF/GLB, PLY, OBJ) as a Home without semantics (category 'unlabeled').

    up_axis None: the "up" of a sibling <name>.stage_config.json (habitat's stage config), else
    y for glTF (its convention) and z for the others.
    """
    ls = labelspace or load_labelspace()
    _, v, t = _read_mesh(Path(path), up_axis)
    n = len(t)
    return Home(-1, (), (), (), 3.0, v, t, np.zeros(n, np.int32), np.full(n, ls.index("unlabeled"), np.int32))


def read_hm3d_semantic_txt(path: Path | str) -> dict[int, tuple[str, str, int]]:
    """HM3D's <scene>.semantic.txt: {object id: (hex colour 'RRGGBB', category name, region id)}."""
    lines = Path(path).read_text().splitlines()
    if not lines or lines[0].strip() != HM3D_TXT_HEADER:
        raise SimError(f"{path} does not start with {HM3D_TXT_HEADER!r}; is it an HM3D semantic.txt?")
    out = {}
    for k, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        parts = line.split(",")
        try:
            oid, colour, region = int(parts[0]), parts[1].strip().upper(), int(parts[-1])
            name = ",".join(parts[2:-1]).strip().strip('"')
        except (ValueError, IndexError) as err:
            raise SimError(f"{path} line {k} {line!r} is not 'id,RRGGBB,\"name\",region'") from err
        out[oid] = (colour, name, region)
    return out


def _triangle_colours(mesh, n_triangles: int) -> np.ndarray:
    """(M, 3) uint8 colour per triangle: its first vertex's colour, or the texture at its UV centroid."""
    tri = np.asarray(mesh.triangles)
    if mesh.has_vertex_colors():
        return np.round(np.asarray(mesh.vertex_colors)[tri[:, 0]] * 255.0).astype(np.uint8)
    if mesh.has_triangle_uvs() and len(mesh.textures) > 0:
        tex = np.asarray(mesh.textures[0])
        uv = np.asarray(mesh.triangle_uvs).reshape(n_triangles, 3, 2).mean(axis=1)
        cols = np.clip((uv[:, 0] * tex.shape[1]).astype(int), 0, tex.shape[1] - 1)
        rows = np.clip((uv[:, 1] * tex.shape[0]).astype(int), 0, tex.shape[0] - 1)
        return tex[rows, cols, :3].astype(np.uint8)
    raise SimError("the semantic mesh has neither vertex colours nor a texture with UVs to read object colours from")


def _category(name: str, ls: LabelSpace) -> int:
    key = name.strip().lower().replace(" ", "_")
    key = SYNONYMS.get(key, key)
    try:
        return ls.index(key)
    except KeyError:
        return ls.index("objects")


def load_hm3d_semantic(
    glb_path: Path | str, txt_path: Path | str | None = None, *, up_axis: str = "y", labelspace: LabelSpace | None = None
) -> Home:
    """An HM3D semantic scene (<scene>.semantic.glb coloured per object + <scene>.semantic.txt).

    Objects of the label space's object labels become SimObjects (ids as in the file, boxes in the
    map frame); structure (walls, floors ...) keeps instance 0; regions become rooms (their
    objects' bounds, floor 0, no label: HM3D regions are unlabelled).
    """
    ls = labelspace or load_labelspace()
    glb = Path(glb_path)
    txt = Path(txt_path) if txt_path is not None else glb.with_name(glb.name.replace(".glb", ".txt"))
    table = read_hm3d_semantic_txt(txt)
    mesh, v, t = _read_mesh(glb, up_axis)
    colours = _triangle_colours(mesh, len(t))
    by_colour = {int(c, 16): oid for oid, (c, _, _) in table.items()}
    packed = (colours[:, 0].astype(np.int64) << 16) | (colours[:, 1].astype(np.int64) << 8) | colours[:, 2]
    ids = np.array([by_colour.get(int(p), 0) for p in packed], np.int32)
    instance = np.zeros(len(t), np.int32)
    category = np.full(len(t), ls.index("unlabeled"), np.int32)
    objects, region_points = [], {}
    for oid, (_, name, region) in sorted(table.items()):
        mask = ids == oid
        if not mask.any():
            continue
        cat = _category(name, ls)
        category[mask] = cat
        pts = v[t[mask].reshape(-1)].astype(float)
        region_points.setdefault(region, []).append(pts)
        if name.lower() in STRUCTURE_NAMES or cat not in ls.object_labels:
            continue
        instance[mask] = oid
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        objects.append(
            SimObject(
                oid,
                ls.name(cat),
                cat,
                tuple(map(float, (lo + hi) / 2)),
                tuple(map(float, lo)),
                tuple(map(float, hi)),
                region + 1,
                (),
            )
        )
    rooms = []
    for region, chunks in sorted(region_points.items()):
        p = np.vstack(chunks)
        rooms.append(SimRoom(region + 1, "", 0, tuple(map(float, p[:, :2].min(0))), tuple(map(float, p[:, :2].max(0)))))
    return Home(-1, tuple(rooms), (), tuple(objects), 3.0, v, t, instance, category)


def floor_height_m(home: Home) -> float:
    """The height of a mesh's (lowest) floor: the lowest level of upward-facing horizontal surface
    holding at least half the area of the largest such level (a slab's top, not its bottom; a
    ceiling slab's top is as large but higher; tables are smaller)."""
    v, t = home.vertices_m.astype(float), home.triangles
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    area = 0.5 * np.linalg.norm(n, axis=1)
    flat = n[:, 2] > 0.95 * np.maximum(2.0 * area, 1e-12)
    if not flat.any():
        raise SimError("the mesh has no horizontal surface to stand on; pass floor_z_m explicitly")
    z = np.round(v[t[flat]][:, :, 2].mean(axis=1) / 0.05) * 0.05
    levels, inverse = np.unique(z, return_inverse=True)
    level_area = np.bincount(inverse, weights=area[flat])
    return float(levels[np.nonzero(level_area >= 0.5 * level_area.max())[0][0]])


def grid_from_mesh(
    home: Home,
    floor_z_m: float | None = None,
    resolution_m: float = 0.1,
    robot_radius_m: float = 0.25,
    band_m: tuple[float, float] = (0.1, 1.8),
    seed: int = 0,
) -> NavGrid:
    """A NavGrid of a loaded mesh: floor where a downward ray from the band's top lands on the front
    of an upward-facing surface near floor_z_m (default floor_height_m(home)), obstacles where
    surface samples (four per cell area, seeded) lie inside the band. Needs outward-wound triangles."""
    import open3d as o3d

    if floor_z_m is None:
        floor_z_m = floor_height_m(home)
    v, t = home.vertices_m.astype(float), home.triangles
    lo, hi = v[:, :2].min(0) - 0.5, v[:, :2].max(0) + 0.5
    shape = tuple(int(s) for s in np.ceil((hi - lo) / resolution_m))[::-1]
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    counts = np.ceil(4.0 * area / resolution_m**2).astype(int) + 1
    rng = np.random.default_rng(seed)
    idx = np.repeat(np.arange(len(t)), counts)
    r1, r2 = rng.random(len(idx)), rng.random(len(idx))
    s = np.sqrt(r1)
    pts = a[idx] * (1 - s)[:, None] + b[idx] * (s * (1 - r2))[:, None] + c[idx] * (s * r2)[:, None]
    inband = pts[(pts[:, 2] > floor_z_m + band_m[0]) & (pts[:, 2] < floor_z_m + band_m[1])]
    blocked = np.zeros(shape, bool)
    cells = np.floor((inband[:, :2] - lo) / resolution_m).astype(int)
    blocked[cells[:, 1], cells[:, 0]] = True
    rows, cols = np.indices(shape)
    origins = np.stack(
        [
            lo[0] + (cols.ravel() + 0.5) * resolution_m,
            lo[1] + (rows.ravel() + 0.5) * resolution_m,
            np.full(rows.size, floor_z_m + band_m[1]),
        ],
        axis=1,
    )
    rays = np.concatenate([origins, np.tile([0.0, 0.0, -1.0], (len(origins), 1))], axis=1).astype(np.float32)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(home.vertices_m.astype(np.float32)), o3d.core.Tensor(t.astype(np.uint32)))
    ans = scene.cast_rays(o3d.core.Tensor(rays))
    hit_z = origins[:, 2] - ans["t_hit"].numpy()
    # Only the front of an upward-facing surface is floor: a ray starting inside a closed box hits
    # the back of its bottom face.
    floor = ((np.abs(hit_z - floor_z_m) < 0.1) & (ans["primitive_normals"].numpy()[:, 2] > 0.5)).reshape(shape)
    return NavGrid.from_masks(floor, blocked, tuple(lo), resolution_m, robot_radius_m)


@dataclass(frozen=True)
class HabitatGoal:
    """One goal object of a habitat ObjectNav/OVON episode, in the map frame."""

    object_id: int
    category: str
    position_m: tuple[float, float, float]
    view_points_m: tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class HabitatEpisode:
    """A habitat-lab ObjectNav/OVON episode in the map frame (start z = the floor under the agent)."""

    episode_id: str
    scene_id: str
    start: BodyPose
    object_category: str
    geodesic_m: float
    goals: tuple[HabitatGoal, ...]


def load_habitat_episodes(path: Path | str) -> list[HabitatEpisode]:
    """Episodes of a habitat-lab ObjectNav/OVON file (json or json.gz): episodes[] + goals_by_category."""
    p = Path(path)
    raw = gzip.decompress(p.read_bytes()) if p.suffix == ".gz" else p.read_bytes()
    data = json.loads(raw)
    if "episodes" not in data:
        raise SimError(f"{p} has no 'episodes' list; is it a habitat-lab episode file?")
    goals_by_category = data.get("goals_by_category", {})
    out = []
    for ep in data["episodes"]:
        try:
            key = f"{Path(ep['scene_id']).name}_{ep['object_category']}"
            goals = []
            for g in goals_by_category.get(key, ep.get("goals", [])):
                vps = [tuple(map(float, habitat_to_map(vp["agent_state"]["position"])[0])) for vp in g.get("view_points", [])]
                goals.append(
                    HabitatGoal(
                        int(g["object_id"]),
                        str(g.get("object_category", ep["object_category"])),
                        tuple(map(float, habitat_to_map(g["position"])[0])),
                        tuple(vps),
                    )
                )
            x, y, z = habitat_to_map(ep["start_position"])[0]
            start = BodyPose(float(x), float(y), habitat_rotation_to_yaw(ep["start_rotation"]), float(z))
            out.append(
                HabitatEpisode(
                    str(ep["episode_id"]),
                    str(ep["scene_id"]),
                    start,
                    str(ep["object_category"]),
                    float(ep.get("info", {}).get("geodesic_distance", math.nan)),
                    tuple(goals),
                )
            )
        except (KeyError, TypeError, ValueError) as err:
            raise SimError(
                f"episode {ep.get('episode_id', '?')} of {p} lacks or mangles a field ({err!r}); expected habitat-lab's layout"
            ) from err
    return out
