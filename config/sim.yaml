# The simulator closed loop (`localnav run`, in-process): rendered ZED2i-like streams with
# ground-truth labels on /localnav/semantics, so no segmenter runs. Read by InProcessRuntime.
simulator:
  ros__parameters:                         # the frame rate is the Simulation's (SimulationConfig)
    point_goal_topic: /localnav/point_goal
    pose_command_topic: /localnav/pose_command
    cmd_vel_topic: /cmd_vel
scene_graph_builder:
  ros__parameters:
    voxel_size_m: 0.05                     # paper
    frontier_split_scale_m: 0.5            # paper
    min_frontier_voxels: 45                # paper
    room_modularity_gamma: 2.0             # paper
    rate_hz: 2.0
prompt_composer:
  ros__parameters:
    style: normal
vlm_decider:
  ros__parameters:
    seed: 0
    sampling:
      temperature: 0.7                     # paper
      top_p: 0.8                           # paper
      top_k: 20                            # paper
navigator:
  ros__parameters:
    mode: robot
sru_planner:                               # low-level quadruped runs (localnav_ros/sim/agents.py QuadrupedConfig)
  ros__parameters:
    camera_forward_offset_m: 0.3           # the simulated camera sits 0.3 m ahead of the base's centre
