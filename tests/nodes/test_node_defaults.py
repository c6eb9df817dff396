"""Each node built without parameters holds its config dataclass's defaults: no node keeps a copy of its own.

The nodes declare their configs with runtime.parameters.declare_config, so a default lives in the
dataclass only; these checks catch a node that overrides one (as sru_planner's
camera_forward_offset_m once did, 0.3 against SafetyConfig's 0.0).
"""

import math
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from localnav_ros.decider import DeciderConfig, RecordedAnswer, ReplayConfig, write_trace
from localnav_ros.navigator.config import NavigatorConfig
from localnav_ros.planner.controller import ControllerConfig
from localnav_ros.planner.model import save_checkpoint
from localnav_ros.planner.policy import SruPolicy, SruPolicyConfig
from localnav_ros.planner.safety import SafetyConfig
from localnav_ros.platform.a2w_bridge import BridgeConfig
from localnav_ros.prompting import ComposerConfig, FrameBufferConfig
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.scene_graph import SceneGraphConfig
from localnav_ros.segmentation import SegmenterConfig
from nodes.a2_bridge import A2BridgeNode
from nodes.navigator import NavigatorNode
from nodes.prompt_composer import PromptComposerNode
from nodes.scene_graph_builder import SceneGraphBuilderNode
from nodes.sru_planner import SruPlannerNode
from nodes.vlm_decider import VlmDeciderNode

SMALL_POLICY = SruPolicyConfig(hidden_size=16, encoder_width=8, attention_dim=16, attention_heads=2,
                               attention_queries=2, actor_hidden=(16,))


def test_the_navigator_defaults_are_navigator_configs():
    assert NavigatorNode(InProcessRuntime()).navigator.config == NavigatorConfig()


def test_the_scene_graph_builder_defaults_are_scene_graph_configs():
    node = SceneGraphBuilderNode(InProcessRuntime())
    assert node.config == SceneGraphConfig()
    assert math.isnan(node.get_parameter("floor_z_m").value)  # None: estimate the floor


def test_the_prompt_composer_defaults_are_composer_and_frame_buffer_configs():
    node = PromptComposerNode(InProcessRuntime())
    assert node.composer.config == ComposerConfig() and node.frames.config == FrameBufferConfig()


def test_the_decider_defaults_are_decider_configs(tmp_path):
    trace = tmp_path / "trace.jsonl"
    write_trace(trace, [RecordedAnswer("q0", "<ACTION>done()</ACTION>", 1, 1)])
    node = VlmDeciderNode(InProcessRuntime(), **{"backend": "replay", "replay.trace_path": str(trace)})
    assert node.config == replace(DeciderConfig(), backend="replay", replay=ReplayConfig(trace_path=str(trace)))


def test_the_planner_defaults_are_controller_configs_camera_mount_included(tmp_path):
    torch.manual_seed(0)
    weights = tmp_path / "policy.pt"
    save_checkpoint(weights, SruPolicy(SMALL_POLICY), seed=0, step=0, source_revision="test", train_config={})
    node = SruPlannerNode(InProcessRuntime(), weights_path=str(weights))
    assert node.controller.config == ControllerConfig()  # quadruped limits, 5 Hz
    safety = SafetyConfig()
    assert node.get_parameter("camera_forward_offset_m").value == safety.camera_forward_offset_m
    assert node.get_parameter("camera_pitch_down_deg").value == math.degrees(safety.camera_pitch_down_rad)
    assert node.get_parameter("max_deflection_deg").value == 25.0
    assert node.get_parameter("enable_timeout_s").value == safety.enable_timeout_s == 0.5  # hold to move
    assert node.get_parameter("enable_latching").value is safety.enable_latching is False


def test_the_bridge_defaults_are_bridge_configs():
    assert A2BridgeNode(InProcessRuntime()).config == BridgeConfig()


def test_the_segmenter_defaults_are_segmenter_configs(tmp_path):
    pytest.importorskip("transformers")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "segmentation"))
    from tiny_models import save_tiny_segformer

    from nodes.segmenter import SegmenterNode

    node = SegmenterNode(InProcessRuntime(), model_path=str(save_tiny_segformer(tmp_path)))
    defaults = SegmenterConfig(model_path="")
    for name in ("mapping_path", "labelspace_path", "fallback_label", "device", "num_threads"):
        assert node.get_parameter(name).value == getattr(defaults, name), name
