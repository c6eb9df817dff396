"""Our node graph on real ROS 2, included by the handheld, quadruped, replay and hydra launch files.

Starts the LocalNav nodes as the executables of the localnav_ros package, one per node and
named like it (`ros2 run localnav_ros navigator` runs the same one; see docs/DEPLOYMENT.md):
launch_ros finds them under the package's lib/localnav_ros, where `colcon build` installs them,
and passes name, parameter files, overrides and remappings as `--ros-args`. Each node reads the
platform file (`params_file`), then `extra_params_file` (e.g. the ZED wrapper v4 preset), then
the overrides given as launch arguments; an empty argument leaves the files' value alone.
"""

from __future__ import annotations

import os
from pathlib import Path

from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchContext, LaunchDescription

ROOT = Path(os.environ.get("LOCALNAV_ROOT", Path(__file__).resolve().parents[1]))
CONFIG = ROOT / "config"
PACKAGE = "localnav_ros"

ARGUMENTS = {
    "params_file": (str(CONFIG / "handheld.yaml"), "platform parameter file: config/<platform>.yaml"),
    "extra_params_file": ("", "a parameter file applied on top of params_file (config/zed_v4_preset.yaml)"),
    "use_sim_time": ("false", "true when a bag (ros2 bag play --clock) or a simulator drives /clock"),
    "with_builder": ("true", "start our scene_graph_builder; false when real Hydra publishes the graph"),
    "with_segmenter": ("true", "start the segmenter (needs segmenter_model or segmenter.model_path in the YAML)"),
    "with_planner": ("false", "start the SRU point-goal planner (quadruped)"),
    "with_bridge": ("false", "start the Unitree A2-W sport-API bridge (quadruped)"),
    "with_republisher": ("false", "decompress <topic>/compressed and /compressedDepth (recorded bags)"),
    "segmenter_model": ("", "directory of the segmentation model (save_pretrained layout); '' keeps the YAML's"),
    "decider_backend": ("", "llama_cpp | openai | replay; '' keeps the YAML's"),
    "model_path": ("", "decider GGUF for the llama_cpp backend; '' keeps the YAML's (embedded SmolLM2-135M)"),
    "mmproj_path": ("", "multimodal projector GGUF matching model_path ('' = text only)"),
    "openai_base_url": ("", "OpenAI-compatible endpoint for the openai backend, e.g. http://127.0.0.1:8080/v1"),
    "labelspace": ("", "Hydra label-space YAML shared by segmenter, builder, composer, navigator; '' keeps theirs"),
}

OPTIONAL = {
    "with_builder": "scene_graph_builder",
    "with_segmenter": "segmenter",
    "with_planner": "sru_planner",
    "with_bridge": "a2_bridge",
    "with_republisher": "image_republisher",
}
"""Launch argument -> the node it starts when true."""

# Launch argument -> the (node, parameter) pairs it overrides when not empty.
OVERRIDES = {
    "segmenter_model": (("segmenter", "model_path"),),
    "decider_backend": (("vlm_decider", "backend"),),
    "model_path": (("vlm_decider", "llama_cpp.model_path"),),
    "mmproj_path": (("vlm_decider", "llama_cpp.mmproj_path"),),
    "openai_base_url": (("vlm_decider", "openai.base_url"),),
    "labelspace": (("segmenter", "labelspace_path"), ("scene_graph_builder", "labelspace_path"),
                   ("prompt_composer", "labelspace_path"), ("navigator", "labelspace_path")),
}


def _flag(context: LaunchContext, name: str) -> bool:
    return LaunchConfiguration(name).perform(context).strip().lower() in ("true", "1", "yes")


def _nodes(context: LaunchContext) -> list[Node]:
    files = [LaunchConfiguration("params_file").perform(context)]
    extra = LaunchConfiguration("extra_params_file").perform(context)
    if extra:
        files.append(extra)
    use_sim_time = _flag(context, "use_sim_time")
    overrides: dict[str, dict[str, object]] = {}
    for argument, targets in OVERRIDES.items():
        value = LaunchConfiguration(argument).perform(context)
        for node, parameter in targets if value else ():
            overrides.setdefault(node, {})[parameter] = value

    def node(name: str) -> Node:
        """The node called name, run by the package's executable of the same name."""
        return Node(package=PACKAGE, executable=name, name=name, output="screen", emulate_tty=True,
                    parameters=[*files, {"use_sim_time": use_sim_time, **overrides.get(name, {})}])

    always = ["prompt_composer", "vlm_decider", "navigator"]
    return [node(name) for name in always] + [node(name) for flag, name in OPTIONAL.items() if _flag(context, flag)]


def generate_launch_description() -> LaunchDescription:
    """The graph's arguments and an OpaqueFunction that starts the chosen nodes."""
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (default, text) in ARGUMENTS.items()),
        OpaqueFunction(function=_nodes),
    ])
