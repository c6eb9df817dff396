"""Real Hydra (MIT-SPARK) in place of our scene-graph builder, on the handheld rig.

  ros2 launch localnav_ros hydra.launch.py hydra_launch:=/path/to/hydra.launch.yaml

Hydra publishes hydra_msgs/DsgUpdate on /hydra/backend/dsg; a SetRemap scoped to the Hydra
include renames it to /localnav/dsg, the topic our composer and navigator read, so neither
changes. Hydra's object names are label ids, so the composer and navigator get the label space
Hydra runs with (`labelspace`, ours by default: it is in Hydra's layout). Hydra's own inputs
(RGB, depth, labels = /localnav/semantics from our segmenter, the odom -> zed_camera_link tf)
are set in the Hydra launch/config you point hydra_launch at.
"""

from __future__ import annotations

import os
from pathlib import Path

from launch.actions import DeclareLaunchArgument, GroupAction, IncludeLaunchDescription
from launch.launch_description_sources import AnyLaunchDescriptionSource, PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import SetRemap
from launch_ros.substitutions import FindPackageShare

from launch import LaunchDescription

ROOT = Path(os.environ.get("LOCALNAV_ROOT", Path(__file__).resolve().parents[1]))
CONFIG = ROOT / "config"
LAUNCH = ROOT / "launch"

HYDRA_DSG_TOPIC = "/hydra/backend/dsg"
LOCALNAV_DSG_TOPIC = "/localnav/dsg"


def generate_launch_description() -> LaunchDescription:
    """Hydra with its graph topic remapped, the ZED handheld rig, and our graph without the builder."""
    hydra = GroupAction(scoped=True, actions=[
        SetRemap(src=HYDRA_DSG_TOPIC, dst=LOCALNAV_DSG_TOPIC),
        IncludeLaunchDescription(AnyLaunchDescriptionSource(LaunchConfiguration("hydra_launch"))),
    ])
    camera_and_graph = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(LAUNCH / "handheld.launch.py")),
        launch_arguments={
            "params_file": str(CONFIG / "hydra.yaml"),
            "with_builder": "false",
            "labelspace": LaunchConfiguration("labelspace"),
        }.items(),
    )
    return LaunchDescription([
        DeclareLaunchArgument("hydra_launch",
                              default_value=PathJoinSubstitution([FindPackageShare("hydra_ros"), "launch",
                                                                  "hydra.launch.yaml"]),
                              description="Hydra's launch file (configured for the ZED2i topics)"),
        DeclareLaunchArgument("labelspace", default_value=str(CONFIG / "label_spaces" / "localnav_mpcat40.yaml"),
                              description="the label-space YAML Hydra runs with"),
        hydra,
        camera_and_graph,
    ])
