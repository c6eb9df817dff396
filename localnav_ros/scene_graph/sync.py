"""Pairs depth images with their label image, odometry pose and camera model into Frames.

The node hands over decoded messages as they arrive (any order); `pop_ready` returns the frames
that are complete: a label image with the same stamp (or none after `label_timeout_ns`, so the map
still grows when the segmenter lags; resampled to the depth size if it differs) and an odometry
pose within `pose_tolerance_ns`. Frames that
cannot be completed (no camera_info, no extrinsic, no pose) are dropped and counted by reason.

With `needs_map_odom` the frames are in a map frame: the odometry pose is composed with the
newest map -> odom at or before the frame's stamp (it moves slowly and is published at any
rate, so there is nothing to interpolate), and a frame older than every map -> odom waits like
one without a pose, then is dropped as "no_map_odom".
"""

from __future__ import annotations

from collections import Counter, OrderedDict

import numpy as np

from localnav_ros.scene_graph.frames import Frame, PinholeCamera


class FrameAssembler:
    """Buffers the latest inputs by stamp and assembles Frames in T_odom_optical (T_map_optical
    with needs_map_odom)."""

    def __init__(self, pose_tolerance_ns: int = 50_000_000, label_timeout_ns: int = 500_000_000, history: int = 64,
                 needs_map_odom: bool = False) -> None:
        self.pose_tolerance_ns = pose_tolerance_ns
        self.label_timeout_ns = label_timeout_ns
        self.history = history
        self.needs_map_odom = needs_map_odom
        self._map_odom: OrderedDict[int, np.ndarray] = OrderedDict()
        self.camera: PinholeCamera | None = None
        self.T_base_optical: np.ndarray | None = None
        self._poses: OrderedDict[int, np.ndarray] = OrderedDict()
        self._labels: OrderedDict[int, np.ndarray] = OrderedDict()
        self._depth: OrderedDict[int, tuple[np.ndarray, PinholeCamera, np.ndarray]] = OrderedDict()
        self.drops: Counter[str] = Counter()

    def add_pose(self, stamp_ns: int, T_odom_base: np.ndarray) -> None:
        """An odometry pose of the base frame (the frame the extrinsic starts from)."""
        self._put(self._poses, stamp_ns, np.asarray(T_odom_base, dtype=float))

    def add_map_odom(self, stamp_ns: int, T_map_odom: np.ndarray) -> None:
        """A map -> odom transform from /tf (used with needs_map_odom only)."""
        self._put(self._map_odom, stamp_ns, np.asarray(T_map_odom, dtype=float))

    def add_labels(self, stamp_ns: int, labels: np.ndarray) -> None:
        """A category image stamped like the depth image it segments."""
        self._put(self._labels, stamp_ns, labels)

    def add_depth(self, stamp_ns: int, depth_m: np.ndarray) -> None:
        """A depth image in metres (NaN/inf invalid); waits for its labels and pose."""
        if self.camera is None or self.T_base_optical is None:
            reason = "no_camera_info" if self.camera is None else "no_extrinsic"
            self.drops[reason] += 1
            return
        self._put(self._depth, stamp_ns, (depth_m, self.camera, self.T_base_optical))

    @property
    def pending(self) -> int:
        """Depth images waiting for their labels or pose (not yet integrated, not dropped)."""
        return len(self._depth)

    def pop_ready(self) -> list[Frame]:
        """Frames now complete, oldest first; stale ones without a pose are dropped."""
        if not self._depth:
            return []
        newest_ns = max(self._depth)
        newest_pose_ns = max(self._poses) if self._poses else None
        frames = []
        for stamp_ns in sorted(self._depth):
            labels = self._labels.get(stamp_ns)
            waited_ns = newest_ns - stamp_ns
            if labels is None and waited_ns < self.label_timeout_ns:
                continue
            pose = self._pose_at(stamp_ns)
            if pose is None:
                poses_passed = newest_pose_ns is not None and newest_pose_ns > stamp_ns + self.pose_tolerance_ns
                if poses_passed or waited_ns >= self.label_timeout_ns:
                    self.drops["no_pose"] += 1
                    del self._depth[stamp_ns]
                continue
            if self.needs_map_odom:
                T_map_odom = self._map_odom_at(stamp_ns)
                if T_map_odom is None:
                    if waited_ns >= self.label_timeout_ns:
                        self.drops["no_map_odom"] += 1
                        del self._depth[stamp_ns]
                    continue
                pose = T_map_odom @ pose
            depth, camera, T_base_optical = self._depth.pop(stamp_ns)
            if labels is None:
                self.drops["no_labels"] += 1
            elif labels.shape[:2] != depth.shape:
                labels = _resize_nearest(labels, depth.shape)
            frames.append(Frame(stamp_ns, depth, pose @ T_base_optical, camera, labels))
        return frames

    def _pose_at(self, stamp_ns: int) -> np.ndarray | None:
        if not self._poses:
            return None
        stamps = np.fromiter(self._poses.keys(), dtype=np.int64)
        nearest = int(stamps[np.argmin(np.abs(stamps - stamp_ns))])
        return self._poses[nearest] if abs(nearest - stamp_ns) <= self.pose_tolerance_ns else None

    def _map_odom_at(self, stamp_ns: int) -> np.ndarray | None:
        """The newest map -> odom stamped at or before stamp_ns, or None."""
        earlier = [stamp for stamp in self._map_odom if stamp <= stamp_ns]
        return self._map_odom[max(earlier)] if earlier else None

    def _put(self, store: OrderedDict, stamp_ns: int, value: object) -> None:
        store[int(stamp_ns)] = value
        while len(store) > self.history:
            store.popitem(last=False)


def _resize_nearest(labels: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """A label image resampled (nearest pixel) to the depth image's size: a segmenter may run smaller."""
    rows = (np.arange(shape[0]) * labels.shape[0]) // shape[0]
    cols = (np.arange(shape[1]) * labels.shape[1]) // shape[1]
    return labels[np.ix_(rows, cols)]


def chain_static_transforms(
    static: dict[str, tuple[str, np.ndarray]], from_frame: str, to_frame: str
) -> np.ndarray | None:
    """T_from_to by walking static parent links (child -> (parent, T_parent_child)) up from to_frame."""
    T = np.eye(4)
    frame = to_frame
    for _ in range(len(static) + 1):
        if frame == from_frame:
            return T
        if frame not in static:
            return None
        parent, T_parent_child = static[frame]
        T = T_parent_child @ T
        frame = parent
    return None
