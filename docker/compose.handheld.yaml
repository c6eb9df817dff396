# The handheld rig on the Jetson Orin AGX: the ZED2i wrapper and the LocalNav graph, one container
# each, sharing the host network and IPC (DDS shared memory) so they meet on ROS 2 as one graph.
#
#   MODELS=/ssd/models docker compose -f docker/compose.handheld.yaml up
#
# $MODELS on the host holds vlm/ (GGUF + mmproj), segmenter/ (save_pretrained directory) and,
# optionally, sru/; it is mounted read-only at /models. See docs/DEPLOYMENT.md.
name: localnav-handheld

x-jetson: &jetson
  runtime: nvidia
  network_mode: host
  ipc: host
  restart: "no"
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
    RMW_IMPLEMENTATION: rmw_cyclonedds_cpp
    NVIDIA_DRIVER_CAPABILITIES: all

services:
  zed:
    <<: *jetson
    image: localnav-ros:jetson-zed
    build:
      context: ..
      dockerfile: docker/Dockerfile.zed
    privileged: true                         # the ZED2i is a USB3 device with its own udev rules
    volumes:
      - /dev:/dev
      - zed-settings:/usr/local/zed/settings   # calibration cached across restarts
      - zed-resources:/usr/local/zed/resources # NEURAL depth models downloaded once by the SDK

  localnav:
    <<: *jetson
    image: localnav-ros:jetson
    build:
      context: ..
      dockerfile: docker/Dockerfile.jetson
    depends_on: [zed]
    command:
      - handheld
      - with_zed:=false
      - segmenter_model:=/models/segmenter
      - model_path:=${VLM_GGUF:-}
      - mmproj_path:=${VLM_MMPROJ:-}
    volumes:
      - ${MODELS:-./models}:/models:ro
      - ${BAGS:-./bags}:/bags
      - ${OUT:-./out}:/data

volumes:
  zed-settings:
  zed-resources:
