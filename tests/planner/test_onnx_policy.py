"""The planner on onnxruntime: the shipped weights exported into tmp_path agree with torch on inputs
recorded in a simulator episode, keep the graph contract, refuse wrong inputs, and load no torch."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import pytest

from localnav_ros.planner.depth import preprocess_depth
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.model import DEFAULT_WEIGHTS, SruPlanner, TorchPolicy, load_policy
from localnav_ros.planner.onnx_policy import ONNX_FORMAT, OnnxPolicy
from localnav_ros.training.sru.export import OPSET, export_onnx
from localnav_ros.training.sru.rollout import RolloutConfig, SimWorld, run_episode, sample_episodes

ROOT = Path(__file__).resolve().parents[2]
STEPS = 20
TOLERANCE = 1e-5
"""Largest |onnxruntime - torch| allowed; measured with torch 2.13 and onnxruntime 1.32 over the
recorded 20 steps: 3.3e-6 (on the cell state c; h 1.8e-6, the commands 4.7e-7)."""


class RecordingPlanner:
    """The torch planner, keeping every (depth_m, state) the controller gives it and its command."""

    def __init__(self, planner: SruPlanner) -> None:
        self.planner = planner
        self.steps: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def step(self, depth_m: np.ndarray, state: np.ndarray) -> np.ndarray:
        command = self.planner.step(depth_m, state)
        self.steps.append((depth_m.copy(), state.copy(), command))
        return command

    def reset(self) -> None:
        self.planner.reset()


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    return export_onnx(DEFAULT_WEIGHTS, tmp_path_factory.mktemp("onnx") / "sru_policy.onnx").path


@pytest.fixture(scope="module")
def recorded() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The first 20 policy steps of the torch planner in a validation home (rendered depth, the
    controller's state vector, the command)."""
    world = SimWorld(100_000)
    episode = sample_episodes(world, 1, seed=0)[0]
    source = RecordingPlanner(SruPlanner.load(DEFAULT_WEIGHTS))
    run_episode(world, episode, source, RolloutConfig(max_steps=STEPS + 5))
    assert len(source.steps) >= STEPS
    return source.steps[:STEPS]


def test_onnxruntime_and_torch_agree_over_twenty_recorded_steps_with_the_state_carried(exported, recorded):
    runtimes = (TorchPolicy(load_policy(DEFAULT_WEIGHTS)[0]), OnnxPolicy(exported))
    zeros = np.zeros((1, runtimes[0].hidden_size), np.float32)
    carried = [(zeros, zeros), (zeros, zeros)]
    worst = 0.0
    for depth_m, state, _ in recorded:
        inputs = (preprocess_depth(depth_m)[None, None], state[None])
        (torch_out, onnx_out) = outputs = [r.run(*inputs, *hc) for r, hc in zip(runtimes, carried)]
        worst = max(worst, *(float(np.max(np.abs(a - b))) for a, b in zip(torch_out, onnx_out)))
        carried = [out[1:] for out in outputs]
    assert worst < TOLERANCE


def test_an_onnx_planner_gives_the_torch_planners_commands_and_resets_like_it(exported, recorded):
    planner = SruPlanner.load(exported)
    for _ in range(2):  # the second pass after reset() starts from a fresh memory again
        commands = np.array([planner.step(depth_m, state) for depth_m, state, _ in recorded])
        np.testing.assert_allclose(commands, np.array([command for *_, command in recorded]), atol=TOLERANCE, rtol=0)
        planner.reset()
    assert commands.dtype == np.float32 and commands.shape == (STEPS, 3)


def test_the_graph_takes_and_returns_the_contract_arrays_and_names_its_checkpoint(exported):
    model = onnx.load(exported)

    def signature(values) -> list[tuple[str, list[int], int]]:
        return [(v.name, [d.dim_value for d in v.type.tensor_type.shape.dim], v.type.tensor_type.elem_type)
                for v in values]

    f32 = onnx.TensorProto.FLOAT
    assert signature(model.graph.input) == [("depth", [1, 1, 40, 64], f32), ("state", [1, 16], f32),
                                            ("h", [1, 128], f32), ("c", [1, 128], f32)]
    assert signature(model.graph.output) == [("command", [1, 3], f32), ("h_next", [1, 128], f32),
                                             ("c_next", [1, 128], f32)]
    assert [(o.domain, o.version) for o in model.opset_import if o.domain == ""] == [("", OPSET)]
    assert {p.key: p.value for p in model.metadata_props}["format"] == ONNX_FORMAT
    onnx_info, torch_info = SruPlanner.load(exported).info, load_policy(DEFAULT_WEIGHTS)[1]
    assert (onnx_info.config, onnx_info.seed, onnx_info.step, onnx_info.source_revision) == (
        torch_info.config, torch_info.seed, torch_info.step, torch_info.source_revision)


def test_wrong_inputs_are_refused_with_the_planners_error(exported):
    runtime = OnnxPolicy(exported)
    state, hc = np.zeros((1, 16), np.float32), np.zeros((1, 128), np.float32)
    with pytest.raises(PlannerError, match=r"'depth' is float32 \(1, 1, 20, 32\); expected float32 \(1, 1, 40, 64\)"):
        runtime.run(np.zeros((1, 1, 20, 32), np.float32), state, hc, hc)
    with pytest.raises(PlannerError, match=r"input 'c' is float64 \(1, 128\)"):
        runtime.run(np.zeros((1, 1, 40, 64), np.float32), state, hc, hc.astype(np.float64))
    planner = SruPlanner.load(exported)
    with pytest.raises(PlannerError, match=r"state has shape \(15,\)"):
        planner.step(np.full((360, 640), 2.0, np.float32), np.zeros(15, np.float32))
    with pytest.raises(PlannerError, match=r"depth image has shape \(360, 640, 3\)"):
        planner.step(np.zeros((360, 640, 3), np.float32), np.zeros(16, np.float32))


def test_the_sru_planner_node_on_an_onnx_file_imports_no_torch(exported):
    code = ("import sys; from localnav_ros.runtime import InProcessRuntime; "
            "from nodes.sru_planner import SruPlannerNode; "
            f"node = SruPlannerNode(InProcessRuntime(), weights_path={str(exported)!r}); "
            "print(type(node.controller.source.runtime).__name__, 'torch' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == ["OnnxPolicy", "False"]


def test_files_that_are_not_planner_exports_are_refused_with_the_remedy(tmp_path):
    with pytest.raises(PlannerError, match="does not exist; export one with `localnav train sru-export"):
        OnnxPolicy(tmp_path / "missing.onnx")
    (tmp_path / "garbage.onnx").write_bytes(b"not a graph")
    with pytest.raises(PlannerError, match="onnxruntime cannot load"):
        OnnxPolicy(tmp_path / "garbage.onnx")
    x = onnx.helper.make_tensor_value_info("x", onnx.TensorProto.FLOAT, [1, 3])
    y = onnx.helper.make_tensor_value_info("y", onnx.TensorProto.FLOAT, [1, 3])
    graph = onnx.helper.make_graph([onnx.helper.make_node("Identity", ["x"], ["y"])], "other", [x], [y])
    model = onnx.helper.make_model(graph, opset_imports=[onnx.helper.make_opsetid("", OPSET)])
    onnx.save(model, tmp_path / "other.onnx")
    with pytest.raises(PlannerError, match="is not an SRU planner export \\(metadata format None"):
        OnnxPolicy(tmp_path / "other.onnx")
    onnx.helper.set_model_props(model, {"format": ONNX_FORMAT})
    onnx.save(model, tmp_path / "renamed.onnx")
    with pytest.raises(PlannerError, match=r"has inputs and outputs \{'x': \(\(1, 3\), 'tensor\(float\)'\)"):
        OnnxPolicy(tmp_path / "renamed.onnx")

