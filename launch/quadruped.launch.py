"""The Unitree A2-W: ZED2i wrapper + our graph + SRU planner + sport-API bridge, camera on the robot.

  ros2 launch /opt/localnav_ros/launch/quadruped.launch.py

The camera sits on the A2-W's front mount, given as the static transform base_link ->
zed_camera_link (mount_* arguments: measure your mount). The tf tree allows one parent per
frame, so exactly one source may publish the odometry transform:
  odom_tf_source:=zed    (default) the ZED wrapper publishes odom -> zed_camera_link
                         (visual-inertial); the robot must not publish odom -> base_link, and the
                         mount is published inverted, zed_camera_link -> base_link. The A2-W's
                         sport API reports its state but publishes no tf, hence the default.
  odom_tf_source:=robot  the robot (a leg-odometry bridge) publishes odom -> base_link; the ZED
                         wrapper's publish_tf and publish_map_tf are off, and the mount is
                         published as base_link -> zed_camera_link.
Our nodes read the ZED odometry topic in both cases (topics are not tf), so only tf consumers
(RViz, other robot software) see the difference.

The link to the robot is CycloneDDS on the interface of its 192.168.123.x network:
CYCLONEDDS_URI is set for every process started here to cyclonedds_uri (default: an inherited
CYCLONEDDS_URI, else config/cyclonedds/a2w.xml, whose interface name you edit); RMW_IMPLEMENTATION
must be rmw_cyclonedds_cpp and ROS_DOMAIN_ID unset or 0 in the environment (docs/DEPLOYMENT.md,
section 4).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription, OpaqueFunction
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from launch import LaunchContext, LaunchDescription
from localnav_ros.geometry import make_transform, matrix_to_quat

ROOT = Path(os.environ.get("LOCALNAV_ROOT", Path(__file__).resolve().parents[1]))
CONFIG = ROOT / "config"
LAUNCH = ROOT / "launch"

MOUNT_DEFAULTS = {"mount_x_m": "0.30", "mount_y_m": "0.0", "mount_z_m": "0.10", "mount_pitch_deg": "10.0"}
"""A front-bumper mount, camera pitched 10 degrees down: placeholders, measure yours."""
CYCLONEDDS_FILE = CONFIG / "cyclonedds" / "a2w.xml"
"""The CycloneDDS configuration of the robot link: the interface on 192.168.123.x."""


def _dds_link(context: LaunchContext) -> list:
    """Point CycloneDDS at the robot's network for every process started after this one.

    The launch service spawns its processes with its own os.environ (the real SetEnvironmentVariable
    writes there too), so the ZED wrapper, our nodes and the bridge all join the robot's network;
    an empty cyclonedds_uri leaves the environment as it is.
    """
    uri = LaunchConfiguration("cyclonedds_uri").perform(context)
    if uri:
        os.environ["CYCLONEDDS_URI"] = uri
    return []


def _tf_and_camera(context: LaunchContext) -> list:
    """The ZED include with the tf switches of odom_tf_source, and the static mount transform."""
    source = LaunchConfiguration("odom_tf_source").perform(context)
    if source not in ("robot", "zed"):
        raise ValueError(f"odom_tf_source:={source} must be 'robot' or 'zed'")
    x, y, z, pitch_deg = (float(LaunchConfiguration(k).perform(context)) for k in MOUNT_DEFAULTS)
    pitch = math.radians(pitch_deg)
    R = np.array([[math.cos(pitch), 0.0, math.sin(pitch)], [0.0, 1.0, 0.0], [-math.sin(pitch), 0.0, math.cos(pitch)]])
    T_base_camera = make_transform(R, (x, y, z))
    zed_owns_tf = source == "zed"
    T, parent, child = ((np.linalg.inv(T_base_camera), "zed_camera_link", "base_link") if zed_owns_tf
                        else (T_base_camera, "base_link", "zed_camera_link"))
    qx, qy, qz, qw = (f"{v:.9f}" for v in matrix_to_quat(T[:3, :3]))
    mount = Node(package="tf2_ros", executable="static_transform_publisher", name="camera_mount",
                 arguments=["--x", f"{T[0, 3]:.6f}", "--y", f"{T[1, 3]:.6f}", "--z", f"{T[2, 3]:.6f}",
                            "--qx", qx, "--qy", qy, "--qz", qz, "--qw", qw,
                            "--frame-id", parent, "--child-frame-id", child])
    zed = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(PathJoinSubstitution([FindPackageShare("zed_wrapper"), "launch",
                                                            "zed_camera.launch.py"])),
        launch_arguments={
            "camera_model": "zed2i",
            "camera_name": "zed",
            "ros_params_override_path": str(CONFIG / "zed" / "zed2i_quadruped.yaml"),
            "publish_tf": "true" if zed_owns_tf else "false",
            "publish_map_tf": "true" if zed_owns_tf else "false",
        }.items(),
    )
    with_zed = LaunchConfiguration("with_zed").perform(context).lower() == "true"
    return [zed, mount] if with_zed else [mount]


def generate_launch_description() -> LaunchDescription:
    """Arguments, the ZED/tf setup, and our graph with the planner and the bridge."""
    graph = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(LAUNCH / "graph.launch.py")),
        launch_arguments={
            "params_file": str(CONFIG / "quadruped.yaml"),
            "with_planner": "true",
            "with_bridge": LaunchConfiguration("with_bridge"),
        }.items(),
    )
    return LaunchDescription([
        DeclareLaunchArgument("odom_tf_source", default_value="zed", choices=["robot", "zed"],
                              description="who publishes the odometry tf: the ZED (the A2-W publishes none) or "
                                          "the robot (odom -> base_link)"),
        DeclareLaunchArgument("cyclonedds_uri",
                              default_value=os.environ.get("CYCLONEDDS_URI", f"file://{CYCLONEDDS_FILE}"),
                              description="CycloneDDS configuration of the robot link (CYCLONEDDS_URI); "
                                          "'' keeps the environment's"),
        *(DeclareLaunchArgument(name, default_value=value, description="camera mount on base_link (measure yours)")
          for name, value in MOUNT_DEFAULTS.items()),
        DeclareLaunchArgument("with_zed", default_value="true",
                              description="false when the ZED wrapper runs elsewhere (its own container)"),
        DeclareLaunchArgument("with_bridge", default_value="true",
                              description="false: run the planner without commanding the robot (dry run)"),
        OpaqueFunction(function=_dds_link),
        OpaqueFunction(function=_tf_and_camera),
        graph,
    ])
