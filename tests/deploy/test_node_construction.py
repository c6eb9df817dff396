"""Every node a platform file configures is built in-process with that file, and declares every key in it.

The static checks read the node sources; this one runs the constructors, so a parameter that
a node declares only on some path, or a value its config rejects, shows here. What cannot exist
on this machine is replaced: a GPU (device: cuda -> cpu), the robot's segmentation model (a tiny
random one) and, while none is shipped, the SRU weights (an untrained checkpoint).
"""

import importlib

import pytest
from declared import PROJECT_ROOT, ROS_BUILTIN_PARAMETERS

from localnav_ros.runtime import InProcessRuntime, load_parameter_file

CONFIG = PROJECT_ROOT / "config"
PLATFORMS = {
    "handheld": ["handheld.yaml"],
    "quadruped": ["quadruped.yaml"],
    "replay": ["replay.yaml"],
    "replay_zed_v4": ["replay.yaml", "zed_v4_preset.yaml"],
    "hydra": ["hydra.yaml"],
    "sim": ["sim.yaml"],
}
NOT_BUILT_HERE = {"simulator": "SimulatorNode takes a Simulation built by the closed-loop runner; checked statically"}


class RecordingRuntime(InProcessRuntime):
    """An InProcessRuntime that notes every parameter each node declares."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.declared: dict[str, set[str]] = {}

    def create_node(self, name, overrides):
        backend = super().create_node(name, overrides)
        names = self.declared.setdefault(name, set())
        declare = backend.declare_parameter

        def recording(parameter, default):
            names.add(parameter)
            return declare(parameter, default)

        backend.declare_parameter = recording
        return backend


@pytest.fixture(scope="session")
def stand_ins(tmp_path_factory):
    """Parameter overrides, per node, for what this machine lacks."""
    from tiny_models import save_tiny_segformer

    from localnav_ros.planner.model import DEFAULT_WEIGHTS, save_checkpoint
    from localnav_ros.planner.policy import SruPolicy, SruPolicyConfig

    overrides = {"segmenter": {"model_path": str(save_tiny_segformer(tmp_path_factory.mktemp("segformer"))),
                               "device": "cpu"}}
    if not DEFAULT_WEIGHTS.is_file():
        import torch

        torch.manual_seed(0)
        path = tmp_path_factory.mktemp("sru") / "untrained.pt"
        save_checkpoint(path, SruPolicy(SruPolicyConfig()), seed=0, step=0, source_revision="test", train_config={})
        overrides["sru_planner"] = {"weights_path": str(path)}
    return overrides


@pytest.mark.parametrize("platform", sorted(PLATFORMS))
def test_each_configured_node_builds_with_the_platform_files_and_declares_their_keys(platform, nodes, stand_ins):
    files = [CONFIG / name for name in PLATFORMS[platform]]
    runtime = RecordingRuntime(parameter_files=files)
    configured = {}
    for path in files:
        for node_name, values in load_parameter_file(path).items():
            configured.setdefault(node_name, set()).update(values)
    wildcard = configured.pop("/**", set())
    built = []
    for node_name in sorted(set(configured) - set(NOT_BUILT_HERE)):
        source = nodes[node_name]
        module = importlib.import_module(f"nodes.{source.path.stem}")
        getattr(module, source.class_name)(runtime, **stand_ins.get(node_name, {}))
        unknown = configured[node_name] - runtime.declared[node_name] - ROS_BUILTIN_PARAMETERS
        assert unknown == set(), f"{platform}: {node_name} never declares {sorted(unknown)}"
        built.append(node_name)
    assert built
    declared_anywhere = set().union(*runtime.declared.values()) | ROS_BUILTIN_PARAMETERS
    assert wildcard <= declared_anywhere
    assert runtime.stats().errors == 0
