# ZED ROS 2 wrapper (v5.1+) overrides for a ZED2i on the Unitree A2-W front mount
# (launch/quadruped.launch.py). Same 640x360 stream as the handheld; tracking tuned for a robot.
# publish_tf / publish_map_tf are set by the launch file from odom_tf_source (see its docstring).
/**:
  ros__parameters:
    general:
      grab_resolution: HD720
      grab_frame_rate: 30
      pub_resolution: CUSTOM
      pub_downscale_factor: 2.0
      pub_frame_rate: 15.0
    depth:
      depth_mode: NEURAL
      openni_depth_mode: false
      min_depth: 0.3
      max_depth: 10.0
      point_cloud_freq: 1.0
    pos_tracking:
      pos_tracking_enabled: true
      imu_fusion: true
      area_memory: true
      depth_min_range: 0.3               # ignore the robot's own body in the lower image for VIO
      set_gravity_as_origin: true
      map_frame: map
      odometry_frame: odom
    object_detection:
      od_enabled: false
    body_tracking:
      bt_enabled: false
