"""Checks of launch/*.launch.py: they parse, and every executable, file, topic and argument they name exists.

launch and launch_ros are not installable here, so the files are read (launch_source.py) and
run against a stand-in of the launch API (fake_launch.py, for the nodes they choose at launch
time), not run on ROS; the Docker images are where they run (docs/DEPLOYMENT.md).
"""

import ast

from declared import PROJECT_ROOT, topic_defaults
from launch_source import LAUNCH_DIR, PACKAGE

EXPECTED_LAUNCH_FILES = {"graph.launch.py", "handheld.launch.py", "quadruped.launch.py", "replay.launch.py",
                         "hydra.launch.py"}
EXTERNAL_PACKAGES = {"rviz2": {"rviz2"}, "tf2_ros": {"static_transform_publisher"}}
"""ROS packages whose executables the launch files start, and which ones."""
EXTERNAL_TOPICS = {"/hydra/backend/dsg"}
"""Topics of software we do not ship (Hydra's scene graph)."""
ZED_WRAPPER_ARGUMENTS = {"camera_name", "camera_model", "node_name", "config_path", "serial_number", "publish_urdf",
                         "publish_tf", "publish_map_tf", "publish_imu_tf", "xacro_path", "ros_params_override_path",
                         "svo_path", "use_sim_time", "sim_mode"}
"""zed_wrapper's zed_camera.launch.py arguments (v5.x)."""


def test_every_platform_has_a_launch_file_and_each_parses_with_a_launch_description(launches):
    assert set(launches) == EXPECTED_LAUNCH_FILES
    for name, source in launches.items():
        functions = {n.name for n in source.tree.body if isinstance(n, ast.FunctionDef)}
        assert "generate_launch_description" in functions, name


def test_each_of_our_executables_is_the_node_of_its_name_with_a_main(started_everything, nodes):
    for launch_name, started in started_everything.items():
        for node in started.nodes:
            if node["package"] != PACKAGE:
                continue
            assert node["name"] in nodes, f"{launch_name} starts {node['executable']}: no node of that name"
            source = nodes[node["name"]]
            assert node["executable"] == source.path.stem == node["name"], (launch_name, node)
            assert source.has_main, f"{source.path.name} has no main() for the {node['executable']} executable"


def test_the_graph_launch_file_starts_every_node_that_runs_on_rclpy(started_everything, nodes):
    ours = {n["executable"] for n in started_everything["graph.launch.py"].nodes if n["package"] == PACKAGE}
    assert ours == {s.path.stem for s in nodes.values() if s.has_main}


def test_external_executables_come_from_their_packages(launches, started_everything):
    for source in launches.values():
        for package, executable in source.external_nodes:
            assert executable in EXTERNAL_PACKAGES.get(package, set()), (source.path.name, package, executable)
    for launch_name, started in started_everything.items():
        for node in started.nodes:
            assert node["package"] == PACKAGE or node["executable"] in EXTERNAL_PACKAGES.get(node["package"], set()), (
                launch_name, node)


def test_every_config_and_launch_file_named_exists(launches):
    named = [path for source in launches.values() for path in source.paths]
    assert PROJECT_ROOT / "config" / "rviz" / "localnav.rviz" in named
    missing = [str(p.relative_to(PROJECT_ROOT)) for p in named if not p.exists()]
    assert missing == []


def test_every_topic_named_is_one_the_nodes_use_or_hydra_publishes(launches, nodes):
    known = set().union(*(topic_defaults(s) for s in nodes.values())) | EXTERNAL_TOPICS
    named = set().union(*(s.topics for s in launches.values()))
    assert named and named <= known, sorted(named - known)


def test_arguments_passed_to_an_included_file_are_declared_by_it_or_what_it_includes(launches):
    def declared(name: str, seen: frozenset = frozenset()) -> set[str]:
        source = launches[name]
        below = {i.target for i in source.includes if i.target in launches and i.target not in seen}
        return source.declared_arguments.union(*(declared(b, seen | {name}) for b in below))

    for source in launches.values():
        for include in source.includes:
            if include.target in launches:
                assert include.arguments <= declared(include.target), (source.path.name, include.target)
            elif include.target == "zed_camera.launch.py":
                assert {"camera_model", "ros_params_override_path"} <= include.arguments <= ZED_WRAPPER_ARGUMENTS


def test_graph_overrides_set_parameters_their_nodes_declare(launches, nodes):
    overrides = launches["graph.launch.py"].literals["OVERRIDES"]
    assert set(overrides) <= launches["graph.launch.py"].declared_arguments
    for argument, targets in overrides.items():
        for node, parameter in targets:
            assert parameter in nodes[node].parameters, f"{argument} -> {node}.{parameter} is not declared"


def test_the_quadruped_file_switches_the_zed_odometry_tf_and_publishes_the_mount():
    text = (LAUNCH_DIR / "quadruped.launch.py").read_text()
    for needed in ('"publish_tf"', '"publish_map_tf"', '"base_link"', '"zed_camera_link"', "static_transform_publisher"):
        assert needed in text
