"""The handheld rig: ZED2i wrapper at 640x360 + our graph; the operator follows /localnav/pose_command.

  ros2 launch localnav_ros handheld.launch.py segmenter_model:=/models/mask2former

The ZED wrapper owns the whole tf tree here (map -> odom -> zed_camera_link -> optical frames);
our nodes read its odometry topic. The operator's instructions (WALK_TO / TURN_TO /
LOOK_AROUND / STOP with a short text) are echoed on this terminal; `rviz:=true` also opens RViz
with config/rviz/localnav.rviz (scene graph markers, camera image, point goal, tf).
"""

from __future__ import annotations

import os
from pathlib import Path

from launch.actions import DeclareLaunchArgument, ExecuteProcess, IncludeLaunchDescription
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from launch import LaunchDescription

ROOT = Path(os.environ.get("LOCALNAV_ROOT", Path(__file__).resolve().parents[1]))
CONFIG = ROOT / "config"
LAUNCH = ROOT / "launch"


def generate_launch_description() -> LaunchDescription:
    """ZED wrapper include, our graph include, the pose-command echo and optional RViz."""
    zed = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(PathJoinSubstitution([FindPackageShare("zed_wrapper"), "launch",
                                                            "zed_camera.launch.py"])),
        launch_arguments={
            "camera_model": "zed2i",
            "camera_name": "zed",
            "ros_params_override_path": str(CONFIG / "zed" / "zed2i_640x360.yaml"),
            "publish_tf": "true",
            "publish_map_tf": "true",
        }.items(),
        condition=IfCondition(LaunchConfiguration("with_zed")),
    )
    graph = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(LAUNCH / "graph.launch.py")),
        launch_arguments={
            "params_file": LaunchConfiguration("params_file"),
        }.items(),
    )
    pose_commands = ExecuteProcess(
        cmd=["ros2", "topic", "echo", "/localnav/pose_command", "localnav_msgs/msg/PoseCommand"],
        name="operator_instructions", output="screen", condition=IfCondition(LaunchConfiguration("show_pose_commands")),
    )
    rviz = Node(package="rviz2", executable="rviz2", name="rviz2",
                arguments=["-d", str(CONFIG / "rviz" / "localnav.rviz")], condition=IfCondition(LaunchConfiguration("rviz")))
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=str(CONFIG / "handheld.yaml"),
                              description="platform parameter file (hydra.launch.py passes config/hydra.yaml)"),
        DeclareLaunchArgument("with_zed", default_value="true",
                              description="false when the ZED wrapper runs elsewhere (its own container)"),
        DeclareLaunchArgument("show_pose_commands", default_value="true", description="echo operator instructions"),
        DeclareLaunchArgument("rviz", default_value="false", description="open RViz with config/rviz/localnav.rviz"),
        zed, graph, pose_commands, rviz,
    ])
