# Parameters of this bag's regression replays, on top of config/replay.yaml: the quadruped graph
# (point goals for the SRU planner, which publishes /cmd_vel) without the operator's deadman, since
# a bag has no /localnav/enable. The bag's frames come every 0.6 s, so depth and odometry count as
# stale only after 1 s (a live ZED2i publishes at 15 Hz and keeps the 0.5 s default). The recorded
# base moved as it was driven then, not as the planner now commands, so the stall check and the
# recovery (which watch the base's progress) are off.
navigator:
  ros__parameters:
    mode: robot
sru_planner:
  ros__parameters:
    platform: quadruped
    require_enable: false
    depth_timeout_s: 1.0
    odom_timeout_s: 1.0
    stall_ticks: 0
    recovery_window_s: 0.0
