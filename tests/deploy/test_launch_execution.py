"""The launch files executed against a stand-in of the launch API (fake_launch.py): what each would start.

Not ROS: this catches errors in the files' own Python (the argument plumbing, the mount
transform, the node selection) that reading them cannot; the real run is on the robot.
"""

import numpy as np
import pytest
from declared import PROJECT_ROOT
from fake_launch import run_launch

from localnav_ros.geometry import make_transform

LAUNCH = PROJECT_ROOT / "launch"
CONFIG = PROJECT_ROOT / "config"
CORE = {"prompt_composer", "vlm_decider", "navigator"}


def nodes_by_name(started) -> dict:
    return {n["name"]: n for n in started.nodes}


def zed_include(started) -> dict:
    (include,) = [i for i in started.includes if i["target"].endswith("zed_camera.launch.py")]
    return include["arguments"]


def transform_of(arguments: list[str]) -> tuple[np.ndarray, str, str]:
    """T_parent_child, parent and child of static_transform_publisher's named arguments."""
    values = dict(zip(arguments[::2], arguments[1::2]))
    from localnav_ros.geometry import quat_to_matrix

    R = quat_to_matrix(tuple(float(values[f"--q{a}"]) for a in "xyzw"))
    return make_transform(R, tuple(float(values[f"--{a}"]) for a in "xyz")), values["--frame-id"], values["--child-frame-id"]


def test_the_handheld_rig_starts_the_camera_and_the_graph_without_planner_or_bridge():
    started = run_launch(LAUNCH / "handheld.launch.py")
    nodes = nodes_by_name(started)
    assert set(nodes) == CORE | {"scene_graph_builder", "segmenter"}
    assert all(n["parameters"][0] == str(CONFIG / "handheld.yaml") for n in nodes.values())
    assert all(n["parameters"][-1]["use_sim_time"] is False and n["package"] == "localnav_ros" for n in nodes.values())
    zed = zed_include(started)
    assert zed["camera_model"] == "zed2i" and zed["publish_tf"] == "true"
    assert (PROJECT_ROOT / zed["ros_params_override_path"]).is_file()
    assert ["ros2", "topic", "echo", "/localnav/pose_command", "localnav_msgs/msg/PoseCommand"] in [
        p["cmd"] for p in started.processes]


def test_model_arguments_reach_the_decider_and_empty_ones_change_nothing():
    started = run_launch(LAUNCH / "handheld.launch.py", {"model_path": "/models/vlm/m.gguf", "with_zed": "false",
                                                          "extra_params_file": str(CONFIG / "zed_v4_preset.yaml")})
    decider = nodes_by_name(started)["vlm_decider"]
    assert decider["parameters"][1] == str(CONFIG / "zed_v4_preset.yaml")
    assert decider["parameters"][-1] == {"use_sim_time": False, "llama_cpp.model_path": "/models/vlm/m.gguf"}
    assert not [i for i in started.includes if i["target"].endswith("zed_camera.launch.py")]


@pytest.mark.parametrize("source, zed_tf", [("robot", "false"), ("zed", "true")])
def test_the_quadruped_publishes_the_mount_once_and_only_one_odometry_tf(source, zed_tf):
    started = run_launch(LAUNCH / "quadruped.launch.py", {"odom_tf_source": source})
    nodes = nodes_by_name(started)
    assert CORE | {"sru_planner", "a2_bridge"} <= set(nodes)
    assert nodes["sru_planner"]["parameters"][0] == str(CONFIG / "quadruped.yaml")
    assert zed_include(started)["publish_tf"] == zed_tf == zed_include(started)["publish_map_tf"]
    T, parent, child = transform_of(nodes["camera_mount"]["arguments"])
    pitch = np.radians(10.0)
    R = np.array([[np.cos(pitch), 0, np.sin(pitch)], [0, 1, 0], [-np.sin(pitch), 0, np.cos(pitch)]])
    T_base_camera = make_transform(R, (0.30, 0.0, 0.10))
    if source == "robot":
        assert (parent, child) == ("base_link", "zed_camera_link")
        np.testing.assert_allclose(T, T_base_camera, atol=1e-6)
    else:
        assert (parent, child) == ("zed_camera_link", "base_link")
        np.testing.assert_allclose(T @ T_base_camera, np.eye(4), atol=1e-6)


def test_an_unknown_odometry_tf_source_is_refused():
    with pytest.raises(ValueError, match="odom_tf_source:=both is not one of"):
        run_launch(LAUNCH / "quadruped.launch.py", {"odom_tf_source": "both"})


def test_replay_plays_the_bag_with_clock_and_runs_every_node_on_sim_time():
    started = run_launch(LAUNCH / "replay.launch.py", {"bag": "/bags/run1"})
    nodes = nodes_by_name(started)
    assert CORE | {"image_republisher", "scene_graph_builder"} <= set(nodes) and "a2_bridge" not in nodes
    assert all(n["parameters"][-1]["use_sim_time"] is True for n in nodes.values())
    (player,) = started.processes
    assert player["cmd"][:5] == ["ros2", "bag", "play", "/bags/run1", "--clock"]


def test_replay_needs_a_bag():
    with pytest.raises(KeyError, match="required launch argument 'bag'"):
        run_launch(LAUNCH / "replay.launch.py")


def test_hydra_replaces_our_builder_and_its_graph_topic_is_remapped_to_ours():
    started = run_launch(LAUNCH / "hydra.launch.py", {"hydra_launch": "/opt/hydra/hydra.launch.yaml"})
    nodes = nodes_by_name(started)
    assert "scene_graph_builder" not in nodes and CORE | {"segmenter"} <= set(nodes)
    assert all(n["parameters"][0] == str(CONFIG / "hydra.yaml") for n in nodes.values())
    labelspace = str(CONFIG / "label_spaces" / "localnav_mpcat40.yaml")
    assert nodes["navigator"]["parameters"][-1]["labelspace_path"] == labelspace
    assert nodes["prompt_composer"]["parameters"][-1]["labelspace_path"] == labelspace
    (hydra,) = [i for i in started.includes if i["target"] == "/opt/hydra/hydra.launch.yaml"]
    assert hydra["remaps"] == [("/hydra/backend/dsg", "/localnav/dsg")]
    assert all(i["remaps"] == [] for i in started.includes if i is not hydra)
