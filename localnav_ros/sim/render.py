"""RGB, depth and label images of a home by ray casting (open3d RaycastingScene, Embree).

One ray per pixel through the pixel's position, with direction ((u - cx)/fx, (v - cy)/fy, 1) in
the optical frame: the ray parameter at the hit is then the z-depth itself, the quantity a depth
camera publishes. RGB is the hit triangle's albedo (per category, or the object's colour
attribute, with a per-instance tint so neighbours differ) under Lambertian shading from a fixed
two-sided directional light plus ambient: the shade depends on the triangle only, so the whole
colour lookup is one table built at construction and a frame costs one gather after the cast.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from localnav_ros.sim.camera import CameraIntrinsics
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home
from localnav_ros.sim.priors import COLOURS_RGB

_LIGHT_DIR = np.array([0.45, 0.75, 0.5]) / np.linalg.norm([0.45, 0.75, 0.5])
_STRUCTURE_RGB = {1: (205, 195, 175), 2: (140, 105, 75), 17: (240, 240, 235), 16: (150, 120, 90), 30: (90, 90, 95)}


@dataclass(frozen=True)
class RenderedFrame:
    """One rendered view. rgb (H, W, 3) uint8; depth_m (H, W) float32 clean z-depth, inf on a miss;
    instance (H, W) uint16 SimObject.id (0 = structure or nothing); category (H, W) uint16
    label-space index (0 = void where nothing is hit). The arrays are read-only: Renderer hands
    the same frame out again for an unchanged pose."""

    rgb: np.ndarray
    depth_m: np.ndarray
    instance: np.ndarray
    category: np.ndarray


def category_rgb(category: int) -> tuple[int, int, int]:
    """A fixed, well-spread colour per label-space category (structure gets plausible tones)."""
    if category in _STRUCTURE_RGB:
        return _STRUCTURE_RGB[category]
    hue = (category * 0.618033988749895) % 1.0
    h6 = hue * 6.0
    x = 1.0 - abs(h6 % 2.0 - 1.0)
    rgb = [(1, x, 0), (x, 1, 0), (0, 1, x), (0, x, 1), (x, 0, 1), (1, 0, x)][int(h6) % 6]
    return tuple(int(40 + 180 * v) for v in rgb)


def triangle_albedo(home: Home) -> np.ndarray:
    """(M, 3) float32 albedo in [0, 1] per triangle."""
    table = (
        np.array([category_rgb(c) for c in range(max(int(home.triangle_category.max(initial=0)) + 1, 64))], np.float32) / 255.0
    )
    albedo = table[home.triangle_category]
    for o in home.objects:
        colour = next((COLOURS_RGB[a] for a in o.attributes if a in COLOURS_RGB), None)
        tint = 0.85 + 0.3 * ((o.id * 0.7548776662) % 1.0)  # neighbours of one category differ slightly
        mask = home.triangle_instance == o.id
        base = np.array(colour, np.float32) / 255.0 if colour is not None else albedo[mask]
        albedo[mask] = np.clip(base * tint, 0.0, 1.0)
    return albedo


def shaded_rgb(home: Home) -> np.ndarray:
    """(M, 3) uint8 colour per triangle: albedo times ambient plus two-sided Lambertian light."""
    v = home.vertices_m.astype(np.float64)
    tri = home.triangles
    normal = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    shade = 0.45 + 0.55 * np.abs(normal @ _LIGHT_DIR)
    return (np.clip(triangle_albedo(home) * shade[:, None], 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def _raycasting_scene(home: Home):  # -> open3d.t.geometry.RaycastingScene (open3d imported lazily)
    import open3d as o3d

    if len(home.triangles) == 0:
        raise SimError(f"home {home.seed} has no triangles to ray-cast")
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.ascontiguousarray(home.vertices_m, np.float32)),
        o3d.core.Tensor(np.ascontiguousarray(home.triangles, np.uint32)),
    )
    return scene


class LineOfSight:
    """Which object a straight line of sight meets first: the view-point check of episodes."""

    def __init__(self, home: Home) -> None:
        import open3d as o3d

        self._o3d = o3d
        self._home = home
        self._scene = _raycasting_scene(home)
        self._instance = np.append(home.triangle_instance, 0).astype(np.int64)
        self._miss = len(home.triangles)

    def __deepcopy__(self, memo: dict) -> LineOfSight:
        """Itself: it is read-only once built (and open3d's scene cannot be copied), so forks share it."""
        return self

    def __getstate__(self) -> dict:
        """Pickled as its home: open3d's scene does not pickle and is rebuilt where it is loaded."""
        return {"home": self._home}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["home"])

    def first_instance(self, origins_m: np.ndarray, targets_m: np.ndarray) -> np.ndarray:
        """Instance id (0 = structure or nothing) first hit on each segment origin -> target (N,),
        counting hits up to just past the target."""
        o = np.asarray(origins_m, np.float32).reshape(-1, 3)
        d = np.asarray(targets_m, np.float32).reshape(-1, 3) - o
        rays = np.ascontiguousarray(np.concatenate([o, d], axis=1), np.float32)
        ans = self._scene.cast_rays(self._o3d.core.Tensor(rays))
        t = ans["t_hit"].numpy()
        prim = np.minimum(ans["primitive_ids"].numpy(), np.uint32(self._miss)).astype(np.int64)
        prim[t > 1.0 + 1e-3] = self._miss
        return self._instance[prim]


def _face_planes(home: Home) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(face per triangle (M,), first triangle per face (F,), unit normal per face (F, 3), offset n.x (F,)).

    A box mesh's triangles come in coplanar pairs (boxes_to_mesh), so each pair is one face; any
    other mesh has one face per triangle.
    """
    m = len(home.triangles)
    paired = len(home.boxes) > 0 and m == 12 * len(home.boxes)
    face = np.arange(m) // 2 if paired else np.arange(m)
    first = np.arange(0, m, 2) if paired else np.arange(m)
    v = home.vertices_m.astype(np.float64)
    tri = home.triangles[first]
    n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    return face, first, n, np.einsum("ij,ij->i", n, v[tri[:, 0]])


class Renderer:
    """Ray-casts one home with fixed intrinsics; render() is the only per-frame work.

    With subsample=s > 1, rays are cast on a grid every s pixels; a pixel whose four surrounding
    grid rays hit the same planar face takes that face, its depth computed exactly from the
    face's plane, and only the remaining pixels (edges between faces) get rays of their own. Only
    features thinner than s pixels that fall between grid rays can be lost; subsample=1 casts
    every pixel.

    The home is static, so a view depends on the camera pose alone: render() returns its previous
    frame (read-only arrays) when the pose equals the previous one exactly, as it does for a
    carrier standing still. Forks share the renderer (__deepcopy__), which keeps this correct.
    """

    def __init__(self, home: Home, intrinsics: CameraIntrinsics, *, subsample: int = 2, n_threads: int = 0) -> None:
        import open3d as o3d

        if subsample < 1:
            raise SimError(f"subsample={subsample} must be >= 1 (1 casts a ray per pixel)")
        self._o3d = o3d
        self._home = home
        self.intrinsics = intrinsics
        self._n_threads = n_threads
        self._s = int(subsample)
        self._scene = _raycasting_scene(home)
        w, h = intrinsics.width, intrinsics.height
        self._a32 = ((np.arange(w) - intrinsics.cx) / intrinsics.fx).astype(np.float32)  # optical x / z per column
        self._b32 = ((np.arange(h) - intrinsics.cy) / intrinsics.fy).astype(np.float32)  # optical y / z per row
        self._face, self._face_tri, self._normal, self._offset = _face_planes(home)
        n_faces = len(self._face_tri)
        # One extra entry at the end of each table answers rays that hit nothing.
        self._miss = len(home.triangles)
        self._face = np.append(self._face, n_faces).astype(np.int32)
        self._face_tri = np.append(self._face_tri, self._miss).astype(np.int32)
        self._rgb = np.vstack([shaded_rgb(home), np.zeros((1, 3), np.uint8)])
        self._instance = np.append(home.triangle_instance, 0).astype(np.uint16)
        self._category = np.append(home.triangle_category, 0).astype(np.uint16)
        s = self._s
        self._grid_cols = np.arange((w - 1) // s + 2) * s
        self._grid_rows = np.arange((h - 1) // s + 2) * s
        gr, gc = np.meshgrid(self._grid_rows, self._grid_cols, indexing="ij")
        self._grid_dirs = self._dirs(gr.ravel(), gc.ravel())
        self._last: tuple[np.ndarray, RenderedFrame] | None = None  # (pose, its frame)

    def __deepcopy__(self, memo: dict) -> Renderer:
        """Itself: it is read-only once built (and open3d's scene cannot be copied), so forks share it."""
        return self

    def __getstate__(self) -> dict:
        """Pickled as its home and settings (a fork sent to a worker process); the scene and tables
        are rebuilt where it is loaded, and render the same frames."""
        return {"home": self._home, "intrinsics": self.intrinsics, "subsample": self._s, "n_threads": self._n_threads}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["home"], state["intrinsics"], subsample=state["subsample"], n_threads=state["n_threads"])

    def _cast_rays(self, origin: np.ndarray, R: np.ndarray, dirs_optical: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rays = np.empty((len(dirs_optical), 6), np.float32)
        rays[:, :3] = origin
        rays[:, 3:] = dirs_optical @ R.T
        ans = self._scene.cast_rays(self._o3d.core.Tensor.from_numpy(rays), nthreads=self._n_threads)
        # Misses carry the invalid id 2**32 - 1, so a minimum maps them onto the extra table row.
        return ans["t_hit"].numpy(), np.minimum(ans["primitive_ids"].numpy(), np.uint32(self._miss)).astype(np.int32)

    def _expand(self, block: np.ndarray) -> np.ndarray:
        """A per-block (grid cell) array as a per-pixel (H, W) one."""
        s, k = self._s, self.intrinsics
        return np.repeat(np.repeat(block, s, axis=0)[: k.height], s, axis=1)[:, : k.width]

    def _dirs(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        k = self.intrinsics
        return np.stack([(cols - k.cx) / k.fx, (rows - k.cy) / k.fy, np.ones(len(rows))], axis=1)

    def cast(self, T_map_optical: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(z-depth per pixel (H, W) float32, inf on a miss; hit triangle (H, W), len(triangles) on a miss)."""
        T = np.asarray(T_map_optical, dtype=np.float64)
        if T.shape != (4, 4) or not np.isfinite(T).all():
            raise SimError(f"T_map_optical must be a finite 4x4 transform, got shape {T.shape}")
        R, o = T[:3, :3], T[:3, 3]
        h, w = self.intrinsics.height, self.intrinsics.width
        if self._s == 1:
            rows, cols = np.divmod(np.arange(h * w), w)
            t, tri = self._cast_rays(o, R, self._dirs(rows, cols))
            return t.reshape(h, w), tri.reshape(h, w)
        _, grid_tri = self._cast_rays(o, R, self._grid_dirs)
        grid_face = np.take(self._face, grid_tri).reshape(len(self._grid_rows), len(self._grid_cols))
        block = grid_face[:-1, :-1]
        block_agree = (block == grid_face[:-1, 1:]) & (block == grid_face[1:, :-1]) & (block == grid_face[1:, 1:])
        face = self._expand(block)
        # Depth on a known plane n.x = d along the ray o + t * R @ (a, b, 1): t = (d - n.o) / (n_opt . (a, b, 1)).
        n_opt = np.vstack([self._normal @ R, [0.0, 0.0, 1.0]]).astype(np.float32).T.copy()
        num = np.append(self._offset - self._normal @ o, np.inf).astype(np.float32)
        denom = np.take(n_opt[0], face) * self._a32[None, :]
        denom += np.take(n_opt[1], face) * self._b32[:, None]
        denom += np.take(n_opt[2], face)
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = np.take(num, face) / denom
        redo = ~self._expand(block_agree) | ~(depth > 0)
        tri = np.take(self._face_tri, face)
        rows, cols = np.nonzero(redo)
        if len(rows):
            t, hit = self._cast_rays(o, R, self._dirs(rows, cols))
            depth[rows, cols], tri[rows, cols] = t, hit
        return depth, tri

    def render(self, T_map_optical: np.ndarray) -> RenderedFrame:
        """Render the view of a camera whose optical frame (z forward, x right, y down) is at T_map_optical.

        The arrays of the frame are read-only; an unchanged pose returns the previous frame itself.
        """
        T = np.array(T_map_optical, dtype=np.float64)
        # Bit patterns, not ==: -0.0 and 0.0 compare equal yet could round a ray differently.
        if self._last is not None and T.shape == self._last[0].shape and T.tobytes() == self._last[0].tobytes():
            return self._last[1]
        depth, tri = self.cast(T)
        frame = RenderedFrame(
            rgb=np.take(self._rgb, tri, axis=0),
            depth_m=depth,
            instance=np.take(self._instance, tri),
            category=np.take(self._category, tri),
        )
        for array in (frame.rgb, frame.depth_m, frame.instance, frame.category):
            array.flags.writeable = False
        self._last = (T, frame)
        return frame
