"""Static checks of docker/: what the images copy exists, CUDA flags for Orin, the entrypoint and compose file.

No Docker engine runs here, so the images are not built; docs/DEPLOYMENT.md says what to expect.
"""

import os
import re
import subprocess

import yaml

from declared import PROJECT_ROOT

DOCKER = PROJECT_ROOT / "docker"
DOCKERFILES = sorted(DOCKER.glob("Dockerfile.*"))


def test_every_dockerfile_copies_only_what_the_repository_has():
    assert {p.name for p in DOCKERFILES} == {"Dockerfile.jetson", "Dockerfile.dev", "Dockerfile.zed"}
    for path in DOCKERFILES:
        for source in re.findall(r"^COPY\s+(\S+)\s+\S+", path.read_text(), flags=re.M):
            assert (PROJECT_ROOT / source).exists(), f"{path.name} copies {source}, which does not exist"


def test_the_jetson_image_builds_llama_cpp_with_cuda_for_orin_and_our_messages_with_colcon():
    text = (DOCKER / "Dockerfile.jetson").read_text()
    assert "ARG CUDA_ARCHITECTURES=87" in text
    assert text.count("-DGGML_CUDA=on") == 2 and text.count("-DCMAKE_CUDA_ARCHITECTURES=${CUDA_ARCHITECTURES}") == 2
    assert "COPY msg_schemas /opt/localnav_ws/src/msg_schemas" in text and "colcon build" in text
    assert all((PROJECT_ROOT / "msg_schemas" / pkg / "package.xml").is_file()
               for pkg in ("localnav_msgs", "hydra_msgs", "unitree_api"))


def test_both_images_enter_through_the_entrypoint_and_mount_models_bags_and_outputs():
    for name in ("Dockerfile.jetson", "Dockerfile.dev"):
        text = (DOCKER / name).read_text()
        assert 'ENTRYPOINT ["/opt/localnav_ros/docker/entrypoint.sh"]' in text
        assert 'VOLUME ["/models", "/bags", "/data"]' in text


def test_the_entrypoint_is_valid_bash_and_executable():
    entrypoint = DOCKER / "entrypoint.sh"
    assert os.access(entrypoint, os.X_OK)
    subprocess.run(["bash", "-n", str(entrypoint)], check=True)


def test_the_handheld_compose_file_starts_a_launch_file_with_arguments_it_declares(launches):
    compose = yaml.safe_load((DOCKER / "compose.handheld.yaml").read_text())
    for service in compose["services"].values():
        assert (PROJECT_ROOT / service["build"]["dockerfile"]).is_file()
    launch_name, *arguments = compose["services"]["localnav"]["command"]
    declared = launches[f"{launch_name}.launch.py"].declared_arguments | launches["graph.launch.py"].declared_arguments
    assert {a.split(":=")[0] for a in arguments} <= declared
    assert any(v.endswith(":/models:ro") for v in compose["services"]["localnav"]["volumes"])
