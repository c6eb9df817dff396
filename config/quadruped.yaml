# Unitree A2-W with a ZED2i on its front mount (launch/quadruped.launch.py): the handheld graph plus
# the SRU point-goal planner and the sport-API bridge. The planner moves the robot only while
# /localnav/enable (std_msgs/Bool) is true and re-sent at least every enable_timeout_s: the
# operator's deadman, hold to move. Every safety and motion value is range-checked at start-up:
# one out of range stops the node with its name and the range to set it in.
segmenter:
  ros__parameters:
    model_path: /models/segmenter
    device: cuda
    max_rate_hz: 2.0
scene_graph_builder:
  ros__parameters:
    voxel_size_m: 0.05                     # paper
    frontier_split_scale_m: 0.5            # paper
    min_frontier_voxels: 45                # paper
    room_modularity_gamma: 2.0             # paper
    obstacle_band_m: [0.1, 0.8]            # the A2-W passes under tables higher than 0.8 m
    map_frame: odom
    base_frame: zed_camera_link
    rate_hz: 2.0
prompt_composer:
  ros__parameters:
    style: normal
    tokenizer_gguf_path: smollm2
    check:
      question: "QUESTION: Is {object} {goal}? Answer yes or no."  # the target check; names {object} and {goal}
vlm_decider:
  ros__parameters:
    backend: llama_cpp
    sampling:
      temperature: 0.7                     # paper
      top_p: 0.8                           # paper
      top_k: 20                            # paper
    llama_cpp:
      n_gpu_layers: -1                     # all layers on the Orin's GPU (the Jetson image's llama.cpp has CUDA); 0 = CPU
      flash_attn: true                     # less KV-cache memory and time on the GPU; changes the tokens vs. a CPU run
navigator:
  ros__parameters:
    mode: robot
    goal_tolerance_m: 0.75                 # the SRU planner's tolerance, so both agree on arrival
    check_before_done: true                # ask the decider yes/no about the object before done() ends a task
    max_checks: 2                          # done() checks (asked or refused) per task; the done() after them stands
    check_on_arrival: true                 # also check each object navigate() reaches; a yes ends the task
sru_planner:
  ros__parameters:
    platform: quadruped
    rate_hz: 5.0                           # SRU deployment rate
    goal_tolerance_m: 0.75
    camera_forward_offset_m: 0.30          # camera ahead of base_link: match mount_x_m of the launch file
    camera_height_m: 0.60                  # camera above the floor, standing: base_link height + mount_z_m; measure yours
    camera_pitch_down_deg: 10.0            # match mount_pitch_deg of the launch file
    obstacle_memory_s: 3.0                 # obstacles out of view still stop the base for this long
    stall_ticks: 2                         # ticks commanded but not moving before the direction counts as blocked
    max_deflection_deg: 25.0               # a blocked move turns up to this far to a clear direction; 0 stops instead
    sensor_min_depth_m: 0.3                # the ZED wrapper's depth.min_depth (config/zed/): closer reads -inf
    recovery_window_s: 4.0                 # moved less than recovery_min_progress_m in this long: spin to a clear heading; 0 off
    recovery_min_progress_m: 0.25
    route_lookahead_m: 1.5                 # the policy heads for a point this far down a path around the obstacles seen; 0 off
    route_range_m: 4.0                     # depth points farther than this stay off the route's map
    robot_half_width_m: 0.2
    stop_distance_m: 0.4
    require_enable: true                   # no motion without the deadman /localnav/enable
    enable_timeout_s: 0.5                  # hold to move: an enable older than this stops the base at the next tick
    enable_latching: false                 # true: the last enable holds for ever (a switch); opt-in, not for a robot near people
    base_frame: base_link
    odom_frame: odom
a2_bridge:
  ros__parameters:
    rate_hz: 20.0
    command_timeout_s: 0.5                 # community A2 bridges drop commands older than 500 ms
    request_topic: api/sport/request
