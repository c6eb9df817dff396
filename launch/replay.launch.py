"""Replay a recorded bag through our graph on ROS 2: `ros2 bag play --clock` drives use_sim_time.

  ros2 launch localnav_ros replay.launch.py bag:=/bags/run1 \
      extra_params_file:=$(ros2 pkg prefix localnav_ros)/share/localnav_ros/config/zed_v4_preset.yaml

Every node runs on the bag's clock (use_sim_time:=true), so timers, freshness gates and the
outputs' stamps follow the recording. Bags usually hold compressed images: the image
republisher turns `<topic>/compressed` (colour) and `<topic>/compressedDepth` back into raw
topics. A bag recorded with the ZED wrapper v4.x uses the old names (rgb/image_rect_color,
*_optical_frame): add the v4 preset as extra_params_file. with_segmenter:=false when the bag
already carries /localnav/semantics.
"""

from __future__ import annotations

import os
from pathlib import Path

from launch.actions import DeclareLaunchArgument, ExecuteProcess, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration

from launch import LaunchDescription

ROOT = Path(os.environ.get("LOCALNAV_ROOT", Path(__file__).resolve().parents[1]))
CONFIG = ROOT / "config"
LAUNCH = ROOT / "launch"


def generate_launch_description() -> LaunchDescription:
    """The bag player with --clock and our graph on sim time, with the image republisher."""
    player = ExecuteProcess(
        cmd=["ros2", "bag", "play", LaunchConfiguration("bag"), "--clock", "--rate", LaunchConfiguration("rate"),
             "--delay", LaunchConfiguration("delay_s")],
        name="bag_player", output="screen",
    )
    graph = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(LAUNCH / "graph.launch.py")),
        launch_arguments={
            "params_file": LaunchConfiguration("params_file"),
            "use_sim_time": "true",
            "with_republisher": "true",
            "with_planner": LaunchConfiguration("with_planner"),
        }.items(),
    )
    return LaunchDescription([
        DeclareLaunchArgument("bag", description="[required] rosbag2 folder or file (MCAP or sqlite3)"),
        DeclareLaunchArgument("rate", default_value="1.0", description="playback rate (the VLM needs wall time)"),
        DeclareLaunchArgument("delay_s", default_value="3.0", description="seconds for the nodes to start first"),
        DeclareLaunchArgument("params_file", default_value=str(CONFIG / "replay.yaml"),
                              description="platform parameter file of the recording"),
        DeclareLaunchArgument("with_planner", default_value="false",
                              description="also run the SRU planner on the recorded depth (never the bridge)"),
        graph,
        player,
    ])
