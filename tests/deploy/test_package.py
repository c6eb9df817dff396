"""The ROS package: package.xml files valid, setup.py/setup.cfg install what `ros2 run` and `ros2 launch` need.

colcon and rosdep cannot run here; catkin_pkg (what both use to read package.xml) validates the
manifests, setup.py's data files are checked against the tree, and the executables the launch
files start (run against fake_launch.py) against pyproject.toml's console scripts.
"""

import ast
import configparser
import importlib.util
import re

import pytest
import tomllib
from catkin_pkg.package import parse_package
from declared import NODES_DIR, PROJECT_ROOT
from launch_source import PACKAGE

MANIFESTS = [PROJECT_ROOT / "package.xml", *sorted((PROJECT_ROOT / "msg_schemas").glob("*/package.xml"))]
MESSAGE_TYPE = re.compile(r"([a-z][a-z0-9_]*)/msg/[A-Z][A-Za-z0-9]*")
RUNS_ON_ROS = [*sorted(NODES_DIR.glob("*.py")), *sorted((PROJECT_ROOT / "localnav_ros" / "runtime").glob("*.py")),
               *sorted((PROJECT_ROOT / "localnav_ros" / "adapters").glob("*.py"))]
"""The code whose message types rclpy must be able to import on the robot."""


def message_packages(path) -> set[str]:
    """The packages of the message types a file names as whole string constants ('pkg/msg/Name')."""
    constants = [n.value for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.Constant)]
    return {m.group(1) for c in constants if isinstance(c, str) and (m := MESSAGE_TYPE.fullmatch(c))}


def pyproject() -> dict:
    return tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())


def setup_data_files() -> dict[str, str]:
    """Source file -> install folder of setup.py's data files (setup.py imported, setup() not run)."""
    spec = importlib.util.spec_from_file_location("localnav_setup", PROJECT_ROOT / "setup.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return {source: folder for folder, sources in module.data_files() for source in sources}


@pytest.mark.parametrize("path", MANIFESTS, ids=lambda p: p.parent.name)
def test_every_package_xml_is_a_valid_format_3_manifest(path):
    package = parse_package(str(path))
    package.validate()
    assert package.package_format == 3


def test_the_root_package_is_ament_python_named_like_its_module_at_the_pyproject_version():
    package = parse_package(str(PROJECT_ROOT / "package.xml"))
    assert package.name == PACKAGE and package.get_build_type() == "ament_python"
    assert package.version == pyproject()["project"]["version"]


def test_every_message_package_the_nodes_use_and_the_ros_runtime_are_dependencies():
    package = parse_package(str(PROJECT_ROOT / "package.xml"))
    depends = {d.name for d in package.exec_depends}
    used = set().union(*(message_packages(path) for path in RUNS_ON_ROS))
    assert {"diagnostic_msgs", "localnav_msgs", "hydra_msgs", "unitree_api", "tf2_msgs"} <= used
    assert used - depends == set()
    assert {"rclpy", "rcl_interfaces", "launch", "launch_ros", "tf2_ros"} <= depends
    assert {"python3-numpy", "python3-opencv", "python3-yaml"} <= depends


def test_every_executable_a_launch_file_starts_is_the_console_script_of_its_node(started_everything, nodes):
    scripts = pyproject()["project"]["scripts"]
    wanted = {n["executable"] for s in started_everything.values() for n in s.nodes if n["package"] == PACKAGE}
    assert wanted, "no launch file starts one of our nodes"
    missing = {e: f"nodes.{e}:main" for e in sorted(wanted) if scripts.get(e) != f"nodes.{e}:main"}
    assert missing == {}, "add to [project.scripts] in pyproject.toml: " + ", ".join(
        f'{e} = "{t}"' for e, t in missing.items())
    with_main = {s.path.stem for s in nodes.values() if s.has_main}
    assert {name for name, target in scripts.items() if target.startswith("nodes.")} == with_main


def test_setup_cfg_installs_the_scripts_where_ros2_run_looks_for_them_run_by_the_python3_on_path():
    config = configparser.ConfigParser()
    config.read(PROJECT_ROOT / "setup.cfg")
    assert config["develop"]["script_dir"] == config["install"]["install_scripts"] == f"$base/lib/{PACKAGE}"
    assert config["build_scripts"]["executable"] == "/usr/bin/env python3"


def test_setup_installs_the_index_marker_manifest_launch_config_and_messages_under_share():
    installed = setup_data_files()
    assert [s for s in installed if not (PROJECT_ROOT / s).is_file()] == []
    assert installed[f"resource/{PACKAGE}"] == "share/ament_index/resource_index/packages"
    assert installed["package.xml"] == f"share/{PACKAGE}"
    tree = [p.relative_to(PROJECT_ROOT) for p in (*(PROJECT_ROOT / "launch").glob("*.launch.py"),
                                                   *(PROJECT_ROOT / "config").rglob("*"),
                                                   *(PROJECT_ROOT / "msg_schemas").glob("*/msg/*.msg")) if p.is_file()]
    assert {str(p): installed.get(p.as_posix()) for p in tree} == {
        str(p): f"share/{PACKAGE}/{p.parent.as_posix()}" for p in tree}
