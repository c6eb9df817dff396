"""Our node graph on real ROS 2, included by the handheld, quadruped, replay and hydra launch files.

Starts the LocalNav nodes as the console-script executables the project installs
(`localnav-<node>`, see docs/DEPLOYMENT.md): launch_ros' Node with no package looks the
executable up on PATH, which is where pip puts a (non-colcon) Python package's scripts, and still
passes name, parameter files, overrides and remappings as `--ros-args`. Each node reads the
platform file (`params_file`), then `extra_params_file` (e.g. the ZED wrapper v4 preset), then
the overrides given as launch arguments; an empty argument leaves the files' value alone.
"""

from __future__ import annotations

import os
from pathlib import Path

from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

ROOT = Path(os.environ.get("LOCALNAV_ROOT", Path(__file__).resolve().parents[1]))
CONFIG = ROOT / "config"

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

    def node(executable: str, name: str) -> Node:
        return Node(executable=executable, name=name, output="screen", emulate_tty=True,
                    parameters=[*files, {"use_sim_time": use_sim_time, **overrides.get(name, {})}])

    started = [
        node("localnav-prompt-composer", "prompt_composer"),
        node("localnav-vlm-decider", "vlm_decider"),
        node("localnav-navigator", "navigator"),
    ]
    optional = [
        ("with_builder", "localnav-scene-graph-builder", "scene_graph_builder"),
        ("with_segmenter", "localnav-segmenter", "segmenter"),
        ("with_planner", "localnav-sru-planner", "sru_planner"),
        ("with_bridge", "localnav-a2-bridge", "a2_bridge"),
        ("with_republisher", "localnav-image-republisher", "image_republisher"),
    ]
    started += [node(executable, name) for flag, executable, name in optional if _flag(context, flag)]
    return started


def generate_launch_description() -> LaunchDescription:
    """The graph's arguments and an OpaqueFunction that starts the chosen nodes."""
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (default, text) in ARGUMENTS.items()),
        OpaqueFunction(function=_nodes),
    ])
