"""Parameter YAML per platform: loads as ROS would, names only nodes and parameters that exist, in their types."""

import pytest
from declared import PROJECT_ROOT, ROS_BUILTIN_PARAMETERS, UNKNOWN

from localnav_ros.runtime import RuntimeGraphError, load_parameter_file
from localnav_ros.runtime.parameters import coerce

CONFIG = PROJECT_ROOT / "config"
PLATFORM_FILES = ["handheld.yaml", "quadruped.yaml", "sim.yaml", "replay.yaml", "hydra.yaml", "zed_v4_preset.yaml"]
ZED_FILES = sorted((CONFIG / "zed").glob("*.yaml"))


@pytest.mark.parametrize("name", PLATFORM_FILES)
def test_every_parameter_in_a_platform_file_is_declared_by_its_node_in_its_type(name, nodes):
    files = load_parameter_file(CONFIG / name)
    assert files, f"{name} names no node"
    for node_name, values in files.items():
        if node_name == "/**":
            declared_anywhere = set().union(*(s.parameters for s in nodes.values())) | ROS_BUILTIN_PARAMETERS
            assert set(values) <= declared_anywhere, f"{name}: /** sets {sorted(set(values) - declared_anywhere)}"
            continue
        assert node_name in nodes, f"{name}: {node_name!r} is not a node name; nodes: {sorted(nodes)}"
        declared = nodes[node_name].parameters
        unknown = sorted(set(values) - set(declared) - ROS_BUILTIN_PARAMETERS)
        assert unknown == [], f"{name}: {node_name} does not declare {unknown}"
        for parameter, value in values.items():
            default = declared.get(parameter, UNKNOWN)
            if default is not UNKNOWN:
                coerce(f"{node_name}.{parameter}", value, default)


def test_the_static_reader_finds_parameters_of_every_declaration_shape(nodes):
    assert "style" in nodes["prompt_composer"].parameters                 # through the alias p = self.declare_parameter
    assert nodes["scene_graph_builder"].parameters["voxel_size_m"] == 0.05  # declare_config(..., SceneGraphConfig)
    assert nodes["navigator"].parameters["mode"] == "robot"              # an enum, as its value
    assert nodes["vlm_decider"].parameters["llama_cpp.model_path"] == ""  # nested DeciderConfig, dotted
    assert nodes["sru_planner"].parameters["max_deflection_deg"] == 25.0  # a module constant naming a radians field
    assert nodes["prompt_composer"].parameters["frame_window_s"] == 40.0  # names given inline
    assert "limits.max_forward_mps" not in nodes["a2_bridge"].parameters  # given by the node, not declared
    assert nodes["segmenter"].parameters["max_rate_hz"] == 2.0


def test_a_mistyped_value_is_caught_by_the_type_check(nodes):
    with pytest.raises(RuntimeGraphError, match="must be a bool"):
        coerce("sru_planner.require_enable", "yes", nodes["sru_planner"].parameters["require_enable"])


def test_each_platform_file_configures_the_nodes_its_launch_file_starts():
    expected = {
        "handheld.yaml": {"segmenter", "scene_graph_builder", "prompt_composer", "vlm_decider", "navigator"},
        "quadruped.yaml": {"segmenter", "scene_graph_builder", "prompt_composer", "vlm_decider", "navigator",
                           "sru_planner", "a2_bridge"},
        "hydra.yaml": {"segmenter", "prompt_composer", "vlm_decider", "navigator"},
        "replay.yaml": {"image_republisher", "scene_graph_builder", "vlm_decider", "navigator"},
    }
    for name, node_names in expected.items():
        assert node_names <= set(load_parameter_file(CONFIG / name)), name
    assert "scene_graph_builder" not in load_parameter_file(CONFIG / "hydra.yaml")


def test_every_file_that_runs_the_planner_on_the_quadruped_states_its_camera_mount():
    # SafetyConfig's default offset is 0 (camera above base_link); the A2-W's front mount and the
    # simulated quadruped's camera sit 0.3 m ahead, as launch/quadruped.launch.py's mount_x_m.
    for name in ("quadruped.yaml", "sim.yaml", "replay.yaml"):
        assert load_parameter_file(CONFIG / name)["sru_planner"]["camera_forward_offset_m"] == 0.3, name


def test_the_navigator_mode_matches_who_moves_the_camera():
    modes = {name: load_parameter_file(CONFIG / name)["navigator"]["mode"] for name in ("handheld.yaml", "quadruped.yaml")}
    assert modes == {"handheld.yaml": "handheld", "quadruped.yaml": "robot"}


@pytest.mark.parametrize("path", ZED_FILES, ids=lambda p: p.name)
def test_zed_wrapper_files_publish_640x360_from_hd720(path):
    values = load_parameter_file(path)["/**"]
    assert values["general.grab_resolution"] == "HD720"
    assert values["general.pub_resolution"] == "CUSTOM"
    assert values["general.pub_downscale_factor"] == 2.0
    assert values["depth.openni_depth_mode"] is False


def test_the_v4_preset_renames_images_and_optical_frames_only():
    preset = load_parameter_file(CONFIG / "zed_v4_preset.yaml")
    values = [v for node in preset.values() for v in node.values()]
    flat = [x for v in values for x in (v if isinstance(v, list) else [v])]
    assert "/zed/zed_node/rgb/image_rect_color" in flat and "zed_left_camera_optical_frame" in flat
    assert not any("color/rect" in x or "frame_optical" in x for x in flat)
