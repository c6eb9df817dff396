"""The map frame: where a loop-closing estimator (Hydra, the ZED's area memory) keeps map -> odom on /tf.

Odometry drifts; such an estimator corrects the drift by moving map -> odom, and the scene graph
it (or our builder, with `map_frame: map`) publishes is in map. With a map frame the navigator
composes each odometry pose (odom -> camera) with the newest map -> odom, so the robot's pose,
the graph and the goals it picks from the graph share the map frame. The planner follows odom,
so a goal leaves the node through the same map -> odom, converted again at every send and
resend: after a loop closure the planner's goal moves with the map at the next resend.
Without a map frame (the default) none of this runs and odom is the navigator's frame.
"""

from __future__ import annotations

import numpy as np

from localnav_ros.geometry import invert, make_transform, quat_to_matrix, wrap_angle, yaw_of, yaw_to_quat
from localnav_ros.navigator.goals import PoseGoal
from localnav_ros.scene_graph.types import Vec3


class MapFrame:
    """The newest map -> odom and the conversions between the two frames it gives."""

    def __init__(self, map_frame: str, odom_frame: str) -> None:
        self.map_frame, self.odom_frame = map_frame, odom_frame
        self.T_map_odom: np.ndarray | None = None

    def update(self, T_map_odom: np.ndarray) -> None:
        """A map -> odom from /tf (the newest wins: it moves slowly, and only forward in time matters here)."""
        self.T_map_odom = np.asarray(T_map_odom, dtype=float)

    def pose_in_map(self, T_odom_base: np.ndarray) -> tuple[Vec3, float] | None:
        """The planar pose (position, yaw) of an odometry pose in map; None until map -> odom arrived."""
        if self.T_map_odom is None:
            return None
        T = self.T_map_odom @ np.asarray(T_odom_base, dtype=float)
        x, y, z = (float(v) for v in T[:3, 3])
        return (x, y, z), yaw_of(T[:3, :3])

    def goal_in_odom(self, goal: PoseGoal) -> PoseGoal:
        """A goal of the navigator (map frame) in odom, through the newest map -> odom.

        Raises:
            ValueError: before any map -> odom arrived (the navigator has no pose then, so no goal).
        """
        if self.T_map_odom is None:
            raise ValueError(f"no {self.map_frame} -> {self.odom_frame} transform on /tf yet: "
                             f"a goal in {self.map_frame} cannot be sent in {self.odom_frame}")
        T_map_goal = make_transform(quat_to_matrix(yaw_to_quat(goal.yaw_rad)), goal.position_m)
        T = invert(self.T_map_odom) @ T_map_goal
        x, y, z = (float(v) for v in T[:3, 3])
        return PoseGoal((x, y, z), wrap_angle(yaw_of(T[:3, :3])))
