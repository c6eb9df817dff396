# Replaying a recorded ZED2i bag (launch/replay.launch.py with `ros2 bag play --clock`, or
# `localnav replay`). Every node on the bag's clock; images arrive compressed and go through the
# image republisher. For bags of the ZED wrapper v4.x add config/zed_v4_preset.yaml on top.
/**:
  ros__parameters:
    use_sim_time: true
image_republisher:
  ros__parameters:
    topics:
      - /zed/zed_node/rgb/color/rect/image
      - /zed/zed_node/depth/depth_registered
      - /localnav/semantics
segmenter:
  ros__parameters:
    model_path: /models/segmenter
    max_rate_hz: 2.0
scene_graph_builder:
  ros__parameters:
    voxel_size_m: 0.05                     # paper
    rate_hz: 2.0
vlm_decider:
  ros__parameters:
    backend: llama_cpp
    seed: 0
navigator:
  ros__parameters:
    mode: handheld                         # most recordings are walked with the handheld rig
sru_planner:                               # with_planner:=true on a bag of the A2-W
  ros__parameters:
    camera_forward_offset_m: 0.30          # the front mount of config/quadruped.yaml (mount_x_m)
