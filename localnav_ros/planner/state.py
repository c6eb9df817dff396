"""The policy's 16-value state vector, built from odometry, the last command and the goal.

Layout (all in the body frame, x forward, y left, z up):
  [0:3]   linear velocity, m/s
  [3:6]   angular velocity, rad/s
  [6:9]   projected gravity (unit vector of world -z seen from the body)
  [9:12]  last command (vx m/s, vy m/s, wz rad/s)
  [12:15] goal direction, unit vector (planar: the goal's height is dropped, since point goals
          come from object positions whose height means nothing to a ground robot)
  [15]    log(goal distance in metres + 1)
"""

from __future__ import annotations

import numpy as np

from localnav_ros.planner.errors import PlannerError

STATE_SIZE = 16
"""Entries of the state vector (the layout above)."""


def goal_in_body(T_odom_body: np.ndarray, goal_odom_m: np.ndarray) -> np.ndarray:
    """Planar goal offset (3,) in the body frame, z set to 0, metres."""
    offset = T_odom_body[:3, :3].T @ (np.asarray(goal_odom_m, dtype=float)[:3] - T_odom_body[:3, 3])
    offset[2] = 0.0
    return offset


def planner_state(T_odom_body: np.ndarray, lin_vel_body_mps: np.ndarray, ang_vel_body_rps: np.ndarray,
                  last_command: np.ndarray, goal_odom_m: np.ndarray) -> np.ndarray:
    """State vector (16,) float32 for the policy; see the module docstring for the layout."""
    if T_odom_body.shape != (4, 4):
        raise PlannerError(f"T_odom_body has shape {T_odom_body.shape}; pass a 4x4 transform")
    values = [np.asarray(lin_vel_body_mps, float), np.asarray(ang_vel_body_rps, float),
              np.asarray(last_command, float), np.asarray(goal_odom_m, float)]
    if not all(np.all(np.isfinite(v)) for v in values) or not np.all(np.isfinite(T_odom_body)):
        raise PlannerError(f"planner state inputs hold a non-finite value: {values!r}; check odometry")
    gravity_body = T_odom_body[:3, :3].T @ np.array([0.0, 0.0, -1.0])
    goal = goal_in_body(T_odom_body, goal_odom_m)
    distance_m = float(np.linalg.norm(goal))
    direction = goal / distance_m if distance_m > 1e-6 else np.zeros(3)
    return np.concatenate([values[0], values[1], gravity_body, values[2], direction,
                           [np.log(distance_m + 1.0)]]).astype(np.float32)


def goal_from_state(state: np.ndarray) -> np.ndarray:
    """Planar goal offset (2,) in the body frame, metres, read back from a state vector (the
    inverse of planner_state's goal entries)."""
    return np.asarray(state[12:14], float) * np.expm1(float(state[15]))
