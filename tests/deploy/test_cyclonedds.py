"""The CycloneDDS file of the A2-W link: it parses, names one interface, and the quadruped launch
file and docs/DEPLOYMENT.md point CYCLONEDDS_URI at it."""

import os
import xml.etree.ElementTree as ET

import pytest
from declared import PROJECT_ROOT
from fake_launch import run_launch

A2W_XML = PROJECT_ROOT / "config" / "cyclonedds" / "a2w.xml"
QUADRUPED_LAUNCH = PROJECT_ROOT / "launch" / "quadruped.launch.py"
NS = {"dds": "https://cdds.io/config"}


@pytest.fixture
def clean_environment(monkeypatch):
    """No CYCLONEDDS_URI before the test, and whatever the launch file sets is undone after it."""
    monkeypatch.setenv("CYCLONEDDS_URI", "")
    monkeypatch.delenv("CYCLONEDDS_URI")
    return monkeypatch


def test_the_a2w_file_parses_and_binds_one_named_interface_for_any_domain():
    root = ET.parse(A2W_XML).getroot()
    assert root.tag == "{https://cdds.io/config}CycloneDDS"
    (domain,) = root.findall("dds:Domain", NS)
    assert domain.get("Id") == "any"  # ROS_DOMAIN_ID chooses the domain; the robot's is 0
    (interface,) = domain.findall("dds:General/dds:Interfaces/dds:NetworkInterface", NS)
    assert interface.get("name") == "eth0"


def test_the_quadruped_launch_points_cyclonedds_at_the_a2w_file_by_default(clean_environment):
    run_launch(QUADRUPED_LAUNCH)
    assert os.environ["CYCLONEDDS_URI"] == f"file://{A2W_XML}"


def test_an_inherited_cyclonedds_uri_or_the_launch_argument_wins(clean_environment):
    clean_environment.setenv("CYCLONEDDS_URI", "file:///etc/robot.xml")
    run_launch(QUADRUPED_LAUNCH)
    assert os.environ["CYCLONEDDS_URI"] == "file:///etc/robot.xml"
    run_launch(QUADRUPED_LAUNCH, {"cyclonedds_uri": "file:///tmp/lab.xml"})
    assert os.environ["CYCLONEDDS_URI"] == "file:///tmp/lab.xml"


def test_the_deployment_guide_documents_the_robot_link():
    guide = (PROJECT_ROOT / "docs" / "DEPLOYMENT.md").read_text()
    section = guide[guide.index("## 4."):guide.index("## 5.")]
    for needed in ("config/cyclonedds/a2w.xml", "CYCLONEDDS_URI", "cyclonedds_uri:=", "192.168.123.",
                   "ROS_DOMAIN_ID", "RMW_IMPLEMENTATION=rmw_cyclonedds_cpp", "NetworkInterface"):
        assert needed in section, needed
