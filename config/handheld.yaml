# Handheld rig: ZED2i (HD720 grab, 640x360 published) + Jetson Orin AGX carried by an operator who
# follows /localnav/pose_command. Started by launch/handheld.launch.py. Only values that differ
# from the nodes' defaults or that a user is likely to change are listed; every key is a parameter
# the node declares (tests/deploy checks it). Paper values: LocalNav (ETH Zurich, 2026).
segmenter:
  ros__parameters:
    model_path: /models/segmenter          # save_pretrained directory (docker mount point, see docs/DEPLOYMENT.md)
    device: cuda
    max_rate_hz: 2.0                       # the builder integrates frames only when labels arrive
scene_graph_builder:
  ros__parameters:
    voxel_size_m: 0.05                     # paper
    frontier_split_scale_m: 0.5            # paper
    min_frontier_voxels: 45                # paper
    room_modularity_gamma: 2.0             # paper
    max_range_m: 5.0
    map_frame: odom
    base_frame: zed_camera_link
    optical_frame: zed_left_camera_frame_optical
    rate_hz: 2.0
prompt_composer:
  ros__parameters:
    style: normal
    token_budget: 1500
    image_width_px: 640
    image_height_px: 360
    tokenizer_gguf_path: smollm2           # count tokens with the embedded model's tokenizer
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
      model_path: ""                       # "" = embedded SmolLM2-135M; launch model_path:=/models/vlm/model.gguf
      lora_path: embedded                  # the SFT adapter shipped for it (none on another model); "" = untrained
      check_lora_path: embedded            # the check adapter shipped beside it (with lora_path embedded); "" = lora_path's
      mmproj_path: ""
      n_ctx: 4096
      n_gpu_layers: -1                     # all layers on the Orin's GPU (the Jetson image's llama.cpp has CUDA); 0 = CPU
      flash_attn: true                     # less KV-cache memory and time on the GPU; changes the tokens vs. a CPU run
navigator:
  ros__parameters:
    mode: handheld                         # publish operator pose commands besides point goals
    success_distance_m: 1.0                # paper: ObjectNav success radius
    goal_tolerance_m: 0.75
    approach_tolerance_m: 0.25             # navigate(): walk right up to the spot
    max_queries: 25
    check_before_done: true                # ask the decider yes/no about the object before done() ends a task
    max_checks: 2                          # done() checks (asked or refused) per task; the done() after them stands
    check_on_arrival: true                 # also check each object navigate() reaches; a yes ends the task
