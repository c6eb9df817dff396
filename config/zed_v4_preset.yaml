# Topic and frame names of the ZED ROS 2 wrapper v4.x, for bags recorded with it. Apply on top of a
# platform file: `extra_params_file:=config/zed_v4_preset.yaml` (launch) or a second parameter
# file (`localnav replay --config`). v5.1 renamed rgb/image_rect_color -> rgb/color/rect/image and
# *_optical_frame -> *_frame_optical; depth, odometry and the camera link kept their names.
segmenter:
  ros__parameters:
    rgb_topic: /zed/zed_node/rgb/image_rect_color
prompt_composer:
  ros__parameters:
    rgb_topic: /zed/zed_node/rgb/image_rect_color
    camera_info_topic: /zed/zed_node/rgb/camera_info
scene_graph_builder:
  ros__parameters:
    camera_info_topic: /zed/zed_node/rgb/camera_info
    optical_frame: zed_left_camera_optical_frame
image_republisher:
  ros__parameters:
    topics:
      - /zed/zed_node/rgb/image_rect_color
      - /zed/zed_node/depth/depth_registered
      - /localnav/semantics
