# ZED ROS 2 wrapper (v5.1+) overrides for LocalNav on the handheld rig, passed as
# ros_params_override_path to zed_wrapper's zed_camera.launch.py (camera_model:=zed2i).
# Grab HD720 (1280x720) and publish half of it: 640x360, the stream every LocalNav default
# assumes (prompt image size, camera intrinsics, the builder's pixel strides).
/**:
  ros__parameters:
    general:
      grab_resolution: HD720
      grab_frame_rate: 30
      pub_resolution: CUSTOM
      pub_downscale_factor: 2.0
      pub_frame_rate: 15.0               # the builder and segmenter keep 2-5 Hz of it
    depth:
      depth_mode: NEURAL
      openni_depth_mode: false           # 32FC1 metres (NaN / +-inf kept), what our nodes read best
      min_depth: 0.3
      max_depth: 10.0
      point_cloud_freq: 1.0              # unused by LocalNav: keep the Orin's GPU for the VLM
    pos_tracking:
      pos_tracking_enabled: true
      imu_fusion: true
      area_memory: true
      set_gravity_as_origin: true        # a level odom frame: the builder takes its z as up; a frame
                                         # tilted with the hand-held camera turns far floor into obstacles
      publish_tf: true                   # the launch file sets publish_tf / publish_map_tf again
      publish_map_tf: true
      map_frame: map
      odometry_frame: odom
    object_detection:
      od_enabled: false
    body_tracking:
      bt_enabled: false
