"""Odometry sanity check: a pose that moved faster than the platform can is a jump, not motion.

Integrating across a jump smears the map (a second copy of every wall). One outlier pose is
dropped; when `jump_reset_frames` consecutive poses agree with each other but not with the map's
poses, odometry has really been re-anchored (VIO reset or relocalisation), so the caller resets
the map and starts over from the new poses.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from localnav_ros.scene_graph.config import SceneGraphConfig


class PoseVerdict(Enum):
    """What to do with a frame given its pose."""

    ACCEPT = "accept"
    JUMP = "jump"
    RESET = "reset"


class PoseGate:
    """Compares each pose with the last accepted one and with the last one seen."""

    def __init__(self, config: SceneGraphConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """Forget every pose."""
        self._accepted: tuple[int, np.ndarray] | None = None
        self._seen: tuple[int, np.ndarray] | None = None
        self._agreeing = 0

    def check(self, stamp_ns: int, T_map_optical: np.ndarray) -> PoseVerdict:
        """Verdict on the pose at stamp_ns (stamps must increase; the caller drops older ones)."""
        previous_seen, self._seen = self._seen, (stamp_ns, T_map_optical)
        # A pose that carries on from the jumped ones, and whose position could not have been reached
        # from the old track in the same time, follows the new anchor, even once the old pose is in
        # reach again (at low frame rates it soon is, and accepting it would smear the map). Only the
        # position tells: a re-anchored VIO is displaced, while a fast turn is not a jump.
        follows_jump = (
            self._agreeing > 0 and previous_seen is not None and self._accepted is not None
            and self._plausible(previous_seen, stamp_ns, T_map_optical)
            and not self._plausible((previous_seen[0], self._accepted[1]), stamp_ns, T_map_optical, rotation=False)
        )
        if self._accepted is None or (not follows_jump and self._plausible(self._accepted, stamp_ns, T_map_optical)):
            self._accepted, self._agreeing = (stamp_ns, T_map_optical), 0
            return PoseVerdict.ACCEPT
        self._agreeing = self._agreeing + 1 if follows_jump else 1
        if self._agreeing >= self.config.jump_reset_frames:
            self._accepted, self._agreeing = (stamp_ns, T_map_optical), 0
            return PoseVerdict.RESET
        return PoseVerdict.JUMP

    def _plausible(self, reference: tuple[int, np.ndarray], stamp_ns: int, T: np.ndarray, rotation: bool = True) -> bool:
        cfg = self.config
        dt_s = max(stamp_ns - reference[0], 0) * 1e-9
        T0 = reference[1]
        moved_m = float(np.linalg.norm(T[:3, 3] - T0[:3, 3]))
        cos_angle = (np.trace(T0[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0
        turned_rad = float(np.arccos(np.clip(cos_angle, -1.0, 1.0)))
        return moved_m <= cfg.max_speed_mps * dt_s + cfg.jump_tolerance_m and (
            not rotation or turned_rad <= cfg.max_angular_speed_radps * dt_s + cfg.jump_tolerance_rad
        )
