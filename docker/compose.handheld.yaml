# The handheld rig on the Jetson Orin AGX: the ZED2i wrapper and the LocalNav graph, one container
# each, sharing the host network and IPC so they meet on ROS 2 (Cyclone DDS) as one graph.
#
#   ZED_SDK_RUN_URL=<ZED SDK 5.x .run for L4T 36.x> docker compose -f docker/compose.handheld.yaml build
#   MODELS=/ssd/models docker compose -f docker/compose.handheld.yaml up
#
# (or `up --build` at once; Docker Compose 2.22 or later). The zed image is FROM the localnav image:
# compose v2 builds in parallel and `depends_on` orders only the start, so the zed build names the
# localnav service's image as an additional context, which makes compose build localnav first.
# Build args are passed from the calling shell only when set there (else the Dockerfile's default):
# BASE_IMAGE and TORCH_INDEX_URL (Dockerfile.jetson), ZED_SDK_RUN_URL (required), ZED_WRAPPER_GIT,
# ZED_WRAPPER_REF (Dockerfile.zed).
#
# $MODELS on the host holds vlm/ (GGUF + mmproj), segmenter/ (save_pretrained directory) and,
# optionally, sru/; it is mounted read-only at /models. See docs/DEPLOYMENT.md, section 3.
name: localnav-handheld

x-jetson: &jetson
  runtime: nvidia
  network_mode: host
  ipc: host
  restart: "no"
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
    RMW_IMPLEMENTATION: rmw_cyclonedds_cpp     # as the images set it; a host joining the graph needs the same
    NVIDIA_DRIVER_CAPABILITIES: all

services:
  localnav:
    <<: *jetson
    image: localnav-ros:jetson
    build:
      context: ..
      dockerfile: docker/Dockerfile.jetson
      args:
        - BASE_IMAGE
        - TORCH_INDEX_URL
    # No depends_on on zed: compose's classic builder orders builds along depends_on plus the zed
    # build's service context, so zed -> localnav would close a cycle. The graph waits for the camera.
    command:
      - handheld
      - with_zed:=false
      - segmenter_model:=/models/segmenter
      - model_path:=${VLM_GGUF:-}
      - mmproj_path:=${VLM_MMPROJ:-}
    volumes:
      - ${MODELS:-../models}:/models:ro
      - ${BAGS:-../bags}:/bags
      - ${OUT:-../out}:/data

  zed:
    <<: *jetson
    image: localnav-ros:jetson-zed
    build:
      context: ..
      dockerfile: docker/Dockerfile.zed
      additional_contexts:
        localnav_jetson: service:localnav    # built first; `FROM localnav_jetson` resolves to its image
      args:
        - LOCALNAV_IMAGE=localnav_jetson
        - ZED_SDK_RUN_URL
        - ZED_WRAPPER_GIT
        - ZED_WRAPPER_REF
    privileged: true                         # the ZED2i is a USB3 device with its own udev rules
    volumes:
      - /dev:/dev
      - zed-settings:/usr/local/zed/settings   # calibration cached across restarts
      - zed-resources:/usr/local/zed/resources # NEURAL depth models downloaded once by the SDK

volumes:
  zed-settings:
  zed-resources:
