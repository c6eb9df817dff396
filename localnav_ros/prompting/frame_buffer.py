"""Recent camera frames with their poses, so a decision request can name its look-around window.

RGB, depth and odometry arrive as separate streams, in any order; the buffer pairs each RGB image
with the nearest pose and depth in time. An image newer than every pose waits (a few of them) for
its pose to arrive; one that no pose comes near is dropped and counted. The buffer keeps a
thinned history (keep_rate_hz over window_s) for the panorama, plus the newest frame for the
set-of-marks image. Images are stored at the prompt's size and depth at half of it, which bounds
memory at about 75 MB for the defaults (80 frames). Time is passed in with every message.
"""

from __future__ import annotations

import bisect
import logging
from collections import Counter, deque
from dataclasses import dataclass, replace

import cv2
import numpy as np

from localnav_ros.prompting.marks import CameraFrame, resized

logger = logging.getLogger(__name__)

_RECENT = 64  # poses and depth images kept for pairing (a few seconds at sensor rates)
_PENDING = 4  # RGB images waiting for a pose newer than any received so far


@dataclass(frozen=True)
class FrameBufferConfig:
    """How frames are paired and thinned.

    Attributes:
        keep_rate_hz: at most this many frames per second go into the look-around history.
        window_s: frames older than this (behind the newest) are forgotten.
        max_pose_gap_s: an RGB image needs a pose at most this far from its stamp.
        max_depth_gap_s: a depth image further than this from the RGB stamp is not used.
        width_px: stored image width (the prompt image's).
        height_px: stored image height.
    """

    keep_rate_hz: float = 2.0
    window_s: float = 40.0
    max_pose_gap_s: float = 0.1
    max_depth_gap_s: float = 0.1
    width_px: int = 640
    height_px: int = 360


def _nearest(stamps: list[int], stamp_ns: int, max_gap_ns: int) -> int | None:
    """Index of the stamp nearest stamp_ns within max_gap_ns in a sorted list, or None."""
    i = bisect.bisect_left(stamps, stamp_ns)
    best = min((j for j in (i - 1, i) if 0 <= j < len(stamps)), key=lambda j: abs(stamps[j] - stamp_ns), default=None)
    return best if best is not None and abs(stamps[best] - stamp_ns) <= max_gap_ns else None


class FrameBuffer:
    """Pairs RGB with pose and depth; keeps the newest frame and a thinned recent history."""

    def __init__(self, config: FrameBufferConfig | None = None) -> None:
        """An empty buffer."""
        self.config = config or FrameBufferConfig()
        self.dropped: Counter[str] = Counter()
        self.reset()

    def reset(self) -> None:
        """Forget every frame, pose and depth image."""
        self._poses: deque[tuple[int, np.ndarray]] = deque(maxlen=_RECENT)
        self._depths: deque[tuple[int, np.ndarray]] = deque(maxlen=_RECENT)
        self._pending: deque[tuple[int, np.ndarray, np.ndarray]] = deque()
        self._frames: deque[CameraFrame] = deque()
        self._latest: CameraFrame | None = None

    def add_pose(self, stamp_ns: int, T_map_optical: np.ndarray) -> None:
        """Record the optical frame's pose at stamp_ns."""
        self._insert(self._poses, stamp_ns, np.asarray(T_map_optical, dtype=float))
        waiting, self._pending = self._pending, deque()
        newest_ns = self._poses[-1][0]
        for rgb_stamp_ns, rgb, K in waiting:
            if self._pair(rgb_stamp_ns, rgb, K):
                continue
            if newest_ns - rgb_stamp_ns > self.config.max_pose_gap_s * 1e9:
                self._drop_no_pose(rgb_stamp_ns)
            else:
                self._pending.append((rgb_stamp_ns, rgb, K))

    def add_depth(self, stamp_ns: int, depth_m: np.ndarray) -> None:
        """Record a depth image (metres, NaN unknown), stored at half the prompt image's size.

        Frames already paired without depth within max_depth_gap_s get it: the camera publishes
        rgb and depth of one stamp in either order, and marks need depth to hide occluded objects.
        """
        half = (self.config.width_px // 2, self.config.height_px // 2)
        small = cv2.resize(np.asarray(depth_m, dtype=np.float32), half, interpolation=cv2.INTER_NEAREST)
        self._insert(self._depths, stamp_ns, small)
        gap_ns = int(self.config.max_depth_gap_s * 1e9)

        def filled(frame: CameraFrame) -> CameraFrame:
            late = frame.depth_m is None and abs(frame.stamp_ns - stamp_ns) <= gap_ns
            return replace(frame, depth_m=small) if late else frame

        # Frames are in stamp order: only the newest can lie within the gap.
        for index in range(len(self._frames) - 1, -1, -1):
            if self._frames[index].stamp_ns < stamp_ns - gap_ns:
                break
            self._frames[index] = filled(self._frames[index])
        if self._latest is not None:
            self._latest = filled(self._latest)

    def add_rgb(self, stamp_ns: int, rgb: np.ndarray, K: np.ndarray) -> bool:
        """Pair an RGB image (H, W, 3 RGB, intrinsics K) with pose and depth; False if not (yet) paired.

        An image newer than every pose received so far waits for its pose (see add_pose).
        """
        if self._pair(stamp_ns, rgb, K):
            return True
        if not self._poses or stamp_ns > self._poses[-1][0]:
            if len(self._pending) == _PENDING:
                self._drop_no_pose(self._pending.popleft()[0])
            self._pending.append((stamp_ns, rgb, K))
        else:
            self._drop_no_pose(stamp_ns)
        return False

    def _drop_no_pose(self, stamp_ns: int) -> None:
        self.dropped["no_pose"] += 1
        if self.dropped["no_pose"] == 1:
            logger.warning("rgb at %d ns has no pose within %.2f s; frames wait for odometry",
                           stamp_ns, self.config.max_pose_gap_s)

    def _pair(self, stamp_ns: int, rgb: np.ndarray, K: np.ndarray) -> bool:
        """Store the frame if a pose lies within max_pose_gap_s of its stamp."""
        cfg = self.config
        pose_at = _nearest([s for s, _ in self._poses], stamp_ns, int(cfg.max_pose_gap_s * 1e9))
        if pose_at is None:
            return False
        depth_at = _nearest([s for s, _ in self._depths], stamp_ns, int(cfg.max_depth_gap_s * 1e9))
        frame = resized(
            CameraFrame(
                rgb=np.ascontiguousarray(rgb),
                K=np.asarray(K, dtype=float),
                T_map_optical=self._poses[pose_at][1],
                depth_m=self._depths[depth_at][1] if depth_at is not None else None,
                stamp_ns=stamp_ns,
            ),
            cfg.width_px,
            cfg.height_px,
        )
        self._latest = frame
        period_ns = int(1e9 / cfg.keep_rate_hz)
        if not self._frames or stamp_ns - self._frames[-1].stamp_ns >= period_ns:
            self._frames.append(frame)
        while self._frames and stamp_ns - self._frames[0].stamp_ns > cfg.window_s * 1e9:
            self._frames.popleft()
        return True

    def latest(self) -> CameraFrame | None:
        """The newest paired frame, or None before the first."""
        return self._latest

    def between(self, start_ns: int, end_ns: int) -> list[CameraFrame]:
        """Kept frames stamped in [start_ns, end_ns], oldest first."""
        return [f for f in self._frames if start_ns <= f.stamp_ns <= end_ns]

    @staticmethod
    def _insert(items: deque[tuple[int, np.ndarray]], stamp_ns: int, value: np.ndarray) -> None:
        """Append, keeping stamp order when a message arrives late."""
        if items and stamp_ns < items[-1][0]:
            ordered = sorted([*items, (stamp_ns, value)], key=lambda item: item[0])
            items.clear()
            items.extend(ordered[-(items.maxlen or len(ordered)) :])
        else:
            items.append((stamp_ns, value))
