"""A 0.05 m voxel map of occupied, free and unknown space with per-voxel category fusion.

Dense arrays over a box that grows with what the camera sees (voxblox-style blocks would save
memory at building scale; a home-sized box of 3-byte voxels is ~40 MB and needs no hashing, so
every update is a fancy-indexed numpy write). Per voxel:

- `logodds` int8: 0 = never observed (unknown), > 0 occupied, < 0 free. Surface hits add
  `hit_logodds`, carved rays subtract `miss_logodds`, each at most once per voxel per frame.
- `label`/`votes` uint8: the category that won a Boyer-Moore majority vote over frames (each frame
  votes once per voxel, with that frame's majority label among its pixels); the winner is the true
  majority whenever one exists, in 2 bytes instead of a full histogram. 255 = no label yet.

`structure_version` counts the changes the extractors see apart from vote counts: a voxel turning
unknown, free or occupied, a voxel taking another label, the box growing or being reset. A camera
standing still sends the same frame again and again, which only moves log-odds and votes within
their signs, so the builder reuses its last extraction while the version stays.
"""

from __future__ import annotations

import logging

import numpy as np

from localnav_ros.scene_graph.config import SceneGraphConfig
from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.frames import Frame, pixel_rays

logger = logging.getLogger(__name__)

NO_LABEL = 255
_Z_MARGIN_M = 0.5
_SHAPE_QUANTUM = 8


_MAX_SWEEP_M = 1.0
"""Camera steps up to this long between integrated frames are swept as traversed free space."""


def _column_offsets(config: SceneGraphConfig) -> np.ndarray:
    """(N, 3) voxel offsets of the column carved around the camera: a disk of traversed_radius_m,
    from traversed_depth_m below the camera up to it."""
    r = int(np.ceil(config.traversed_radius_m / config.voxel_size_m))
    di, dj = np.mgrid[-r : r + 1, -r : r + 1]
    disk = np.hypot(di, dj) * config.voxel_size_m <= config.traversed_radius_m
    dk = np.arange(-int(np.ceil(config.traversed_depth_m / config.voxel_size_m)), 1)
    return np.stack(np.broadcast_arrays(di[disk][:, None], dj[disk][:, None], dk[None, :]), axis=-1).reshape(-1, 3)


class VoxelMap:
    """The fused voxel map; `integrate` adds one frame, the arrays are read by the extractors."""

    def __init__(self, config: SceneGraphConfig, invalid_labels: frozenset[int] = frozenset()) -> None:
        self.config = config
        self._label_ok = np.ones(65536, dtype=bool)
        self._label_ok[NO_LABEL:] = False
        for label in invalid_labels:
            self._label_ok[int(label)] = False
        self._body_offsets = _column_offsets(config)
        self.structure_version = 0
        self.reset()

    def reset(self) -> None:
        """Forget everything (after an odometry jump the old map no longer fits the new poses)."""
        self.origin = np.zeros(3, dtype=np.int64)
        self.logodds = np.zeros((0, 0, 0), dtype=np.int8)
        self.label = np.full((0, 0, 0), NO_LABEL, dtype=np.uint8)
        self.votes = np.zeros((0, 0, 0), dtype=np.uint8)
        self.frames_integrated = 0
        self.structure_version += 1
        self._last_camera_m: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int, int]:
        """Voxels along x, y, z."""
        return self.logodds.shape  # type: ignore[return-value]

    def centers_m(self, flat_index: np.ndarray) -> np.ndarray:
        """Map-frame centres (N, 3) in metres of voxels given by flat indices into the arrays."""
        ijk = np.stack(np.unravel_index(flat_index, self.shape), axis=1) + self.origin
        return (ijk + 0.5) * self.config.voxel_size_m

    def z_layer(self, z_m: float) -> int:
        """Array z index of the layer holding height z_m (may lie outside the box)."""
        return int(np.floor(z_m / self.config.voxel_size_m)) - int(self.origin[2])

    def integrate(self, frame: Frame) -> int:
        """Carve free space along rays and mark surface hits with their labels; returns hit count."""
        cfg = self.config
        R = frame.T_map_optical[:3, :3].astype(np.float32)
        t = frame.T_map_optical[:3, 3].astype(np.float32)
        surf_ijk, surf_rows, surf_cols = self._surface_voxels(frame, R, t)
        free_ijk = self._free_voxels(frame, R, t)
        traversed = self._traversed_voxels(t)
        free_ijk = [np.concatenate([f, v]) for f, v in zip(free_ijk, traversed)]
        camera_ijk = [np.floor(t[axis : axis + 1] / cfg.voxel_size_m).astype(np.int32) for axis in range(3)]
        self._ensure_contains([surf_ijk, free_ijk, camera_ijk])
        flat_lo = self.logodds.reshape(-1)
        changed = False
        if len(free_ijk[0]):
            free = self._flat(free_ijk)
            old = flat_lo[free].astype(np.int16)
            values = np.maximum(old - cfg.miss_logodds, -cfg.max_logodds)
            values[values == 0] = -1
            flat_lo[free] = values
            changed = bool(((old >= 0) & (old <= cfg.miss_logodds)).any())  # unknown or weakly occupied -> free
        if len(surf_ijk[0]):
            surf = self._flat(surf_ijk)
            old = flat_lo[surf].astype(np.int16)
            values = np.minimum(old + cfg.hit_logodds, cfg.max_logodds)
            values[values == 0] = 1
            flat_lo[surf] = values
            changed |= bool(((old >= -cfg.hit_logodds) & (old <= 0)).any())  # unknown or weakly free -> occupied
            if frame.labels is not None:
                changed |= self._vote(surf, frame.labels[surf_rows, surf_cols])
        self.frames_integrated += 1
        self.structure_version += changed
        return len(surf_ijk[0])

    def _surface_voxels(self, frame: Frame, R: np.ndarray, t: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
        """Voxel indices (per axis) of valid depth hits, and the pixel rows/columns they came from."""
        cfg = self.config
        stride = cfg.surface_pixel_stride or max(
            1, int(cfg.voxel_size_m * min(frame.camera.fx, frame.camera.fy) / cfg.max_range_m)
        )
        rows, cols, rays, norms = pixel_rays(frame.camera, stride)
        depth = frame.depth_m[np.ix_(rows, cols)].ravel()
        with np.errstate(invalid="ignore"):
            valid = (depth >= cfg.min_range_m) & (depth * norms <= cfg.max_range_m)
        index = np.flatnonzero(valid)
        d = depth[index]
        x, y = rays[index, 0] * d, rays[index, 1] * d
        scale = np.float32(1.0 / cfg.voxel_size_m)
        ijk = [
            np.floor((R[axis, 0] * x + R[axis, 1] * y + R[axis, 2] * d + t[axis]) * scale).astype(np.int32)
            for axis in range(3)
        ]
        return ijk, rows[index // len(cols)], cols[index % len(cols)]

    def _free_voxels(self, frame: Frame, R: np.ndarray, t: np.ndarray) -> list[np.ndarray]:
        """Voxel indices (per axis) of samples every voxel length along rays, short of the hit."""
        cfg = self.config
        rows, cols, rays, norms = pixel_rays(frame.camera, cfg.free_pixel_stride)
        depth = frame.depth_m[np.ix_(rows, cols)].ravel()
        with np.errstate(invalid="ignore"):
            hit = np.isfinite(depth) & (depth >= cfg.min_range_m)
            length = np.where(hit, np.minimum(depth * norms, cfg.max_range_m) - cfg.free_surface_margin_m, 0.0)
            if cfg.carve_too_far:
                length = np.where(np.isposinf(depth), cfg.max_range_m, length)
        counts = np.maximum(np.floor(length / cfg.voxel_size_m), 0).astype(np.int64)
        total = int(counts.sum())
        if total == 0:
            return [np.zeros(0, dtype=np.int32)] * 3
        ray_of_sample = np.repeat(np.arange(len(counts), dtype=np.int32), counts)
        step = np.arange(total, dtype=np.float32) - np.repeat((np.cumsum(counts) - counts).astype(np.float32), counts)
        step += np.float32(0.5)
        directions = ((rays / norms[:, None]) @ R.T).astype(np.float32)
        origin = t / np.float32(cfg.voxel_size_m)
        return [np.floor(directions[:, axis][ray_of_sample] * step + origin[axis]).astype(np.int32) for axis in range(3)]

    def _traversed_voxels(self, camera_m: np.ndarray) -> list[np.ndarray]:
        """Voxel indices (per axis) of the column swept by the camera since the last frame; a step
        longer than _MAX_SWEEP_M is not swept (frames were dropped, the path between is unknown)."""
        cfg = self.config
        last, self._last_camera_m = self._last_camera_m, camera_m.astype(np.float64)
        if cfg.traversed_radius_m <= 0 or cfg.traversed_depth_m <= 0:
            return [np.zeros(0, dtype=np.int32)] * 3
        start = last if last is not None and np.linalg.norm(camera_m - last) <= _MAX_SWEEP_M else camera_m
        steps = max(int(np.ceil(np.linalg.norm(camera_m - start) / cfg.voxel_size_m)), 1)
        path = start + np.linspace(0.0, 1.0, steps + 1)[:, None] * (camera_m - start)
        centres = np.unique(np.floor(path / cfg.voxel_size_m).astype(np.int32), axis=0)
        # Overlapping columns repeat voxels; integrate() writes each repeat the same value.
        keys = (centres[:, None, :] + self._body_offsets[None, :, :]).reshape(-1, 3)
        return [keys[:, axis].astype(np.int32) for axis in range(3)]

    def _vote(self, flat: np.ndarray, labels: np.ndarray) -> bool:
        """One vote per voxel for its majority label among labels; returns whether a voxel's label changed."""
        ok = self._label_ok[labels.astype(np.int64)]
        if not ok.any():
            return False
        keys = np.sort(flat[ok].astype(np.int64) * 256 + labels[ok].astype(np.int64))
        starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
        counts = np.diff(np.r_[starts, len(keys)])
        pair = keys[starts]
        voxel, label = pair >> 8, (pair & 255).astype(np.uint8)
        group = np.flatnonzero(np.r_[True, voxel[1:] != voxel[:-1]])
        best = np.repeat(np.maximum.reduceat(counts, group), np.diff(np.r_[group, len(voxel)]))
        winners = np.flatnonzero(counts == best)
        winners = winners[np.r_[True, voxel[winners[1:]] != voxel[winners[:-1]]]]
        voxel, label = voxel[winners], label[winners]
        flat_label, flat_votes = self.label.reshape(-1), self.votes.reshape(-1)
        old_label, old_votes = flat_label[voxel], flat_votes[voxel].astype(np.int16)
        same = old_label == label
        take = ~same & (old_votes <= 1)
        votes = np.where(same, np.minimum(old_votes + 1, 255), np.where(take, 1, old_votes - 1))
        flat_label[voxel] = np.where(take, label, old_label)
        flat_votes[voxel] = votes.astype(np.uint8)
        return bool(take.any())

    def _flat(self, ijk: list[np.ndarray]) -> np.ndarray:
        """Flat array indices (int32: the box is capped below 2**31 voxels) of per-axis voxel indices."""
        _, ny, nz = self.shape
        ox, oy, oz = (np.int32(v) for v in self.origin)
        return ((ijk[0] - ox) * np.int32(ny) + (ijk[1] - oy)) * np.int32(nz) + (ijk[2] - oz)

    def _ensure_contains(self, point_sets: list[list[np.ndarray]]) -> None:
        """Grow the box (with margin) so every voxel of the per-axis index sets lies inside."""
        sets = [ijk for ijk in point_sets if len(ijk[0])]
        low = np.array([min(int(ijk[axis].min()) for ijk in sets) for axis in range(3)])
        high = np.array([max(int(ijk[axis].max()) for ijk in sets) + 1 for axis in range(3)])
        end = self.origin + np.array(self.shape)
        # Inside means one voxel off every face: object extraction finds 26-neighbours by flat-index
        # offsets, which leave the array (or wrap onto another row) from a voxel on a face.
        if self.logodds.size and np.all(low - 1 >= self.origin) and np.all(high + 1 <= end):
            return
        voxel = self.config.voxel_size_m
        margin = np.array([self.config.map_margin_m] * 2 + [_Z_MARGIN_M]) / voxel
        margin = np.ceil(margin).astype(np.int64)
        new_origin, new_end = low - margin, high + margin
        if self.logodds.size:
            new_origin, new_end = np.minimum(new_origin, self.origin), np.maximum(new_end, end)
        new_shape = -(-(new_end - new_origin) // _SHAPE_QUANTUM) * _SHAPE_QUANTUM
        if int(np.prod(new_shape)) > min(self.config.max_map_voxels, 2**31 - 1):
            raise SceneGraphError(
                f"voxel map would grow to {new_shape.tolist()} voxels ({int(np.prod(new_shape))} > "
                f"max_map_voxels={self.config.max_map_voxels}); raise max_map_voxels or lower max_range_m"
            )
        logger.debug("voxel map grows to %s voxels at origin %s", new_shape.tolist(), new_origin.tolist())
        offset = self.origin - new_origin
        grown = []
        for old, fill in ((self.logodds, 0), (self.label, NO_LABEL), (self.votes, 0)):
            new = np.full(tuple(int(n) for n in new_shape), fill, dtype=old.dtype)
            if old.size:
                sx, sy, sz = old.shape
                new[offset[0] : offset[0] + sx, offset[1] : offset[1] + sy, offset[2] : offset[2] + sz] = old
            grown.append(new)
        self.logodds, self.label, self.votes = grown
        self.origin = new_origin
        self.structure_version += 1
