"""A policy checkpoint (.pt) as one ONNX graph for onnxruntime on the robot (`localnav train sru-export`).

The graph is one control step after the numpy preprocessing, encoder to command, with the SRU
cell's state as inputs and outputs (the contract in localnav_ros.planner.onnx_policy); the
checkpoint's provenance goes into its metadata, so the planner logs the same seed, step and
revision from either file. The export is checked before it is kept: onnxruntime and torch step
the same seeded 20-step sequence, state carried, and must agree to EXPORT_TOLERANCE. Exporting
the same checkpoint with the same torch and onnxscript gives the same bytes.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from localnav_ros.paths import staged
from localnav_ros.planner.depth import DEPTH_SHAPE
from localnav_ros.planner.model import CheckpointInfo, PolicyRuntime, TorchPolicy, load_policy
from localnav_ros.planner.onnx_policy import INPUT_NAMES, ONNX_FORMAT, OUTPUT_NAMES, OnnxPolicy
from localnav_ros.planner.policy import SruPolicy
from localnav_ros.planner.state import STATE_SIZE
from localnav_ros.training.errors import TrainingError

OPSET = 18
"""The exporter's lowest native opset (no version conversion); onnxruntime 1.14 and later run it."""
EXPORT_TOLERANCE = 1e-4
"""Largest |onnxruntime - torch| over the check sequence an export may show (measured: about 1e-5)."""
CHECK_STEPS = 20


class StepGraph(nn.Module):
    """SruPolicy.encode then SruPolicy.step, with (h, c) as separate tensors for the exporter."""

    def __init__(self, policy: SruPolicy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, depth: torch.Tensor, state: torch.Tensor, h: torch.Tensor,
                c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """depth (1, 1, 40, 64), state (1, 16), h, c (1, H) -> command (1, 3), h_next, c_next."""
        command, (h_next, c_next) = self.policy.step(self.policy.encode(depth), state, (h, c))
        return command, h_next, c_next


@dataclass(frozen=True)
class ExportResult:
    """The written graph, its size and the largest onnxruntime-torch difference of its check."""

    path: Path
    megabytes: float
    max_abs_difference: float


def max_abs_difference(a: PolicyRuntime, b: PolicyRuntime, steps: int = CHECK_STEPS, seed: int = 0) -> float:
    """Largest |a - b| over commands and cell states of a seeded sequence of normalised depth
    (uniform in [0, 1]) and states (standard normal), each runtime carrying its own state."""
    rng = np.random.default_rng(seed)
    zeros = np.zeros((1, a.hidden_size), np.float32)
    state_a, state_b = (zeros, zeros), (zeros, zeros)
    largest = 0.0
    for _ in range(steps):
        depth = rng.uniform(0.0, 1.0, (1, 1, *DEPTH_SHAPE)).astype(np.float32)
        state = rng.normal(size=(1, STATE_SIZE)).astype(np.float32)
        out_a, out_b = a.run(depth, state, *state_a), b.run(depth, state, *state_b)
        largest = max(largest, *(float(np.max(np.abs(x - y))) for x, y in zip(out_a, out_b)))
        state_a, state_b = out_a[1:], out_b[1:]
    return largest


def export_graph(policy: SruPolicy, info: CheckpointInfo, out: Path) -> None:
    """Write the policy's step graph to out (one file, weights inside) with info as metadata."""
    hidden = policy.config.hidden_size
    example = (torch.zeros(1, 1, *DEPTH_SHAPE), torch.zeros(1, STATE_SIZE), torch.zeros(1, hidden),
               torch.zeros(1, hidden))
    program = torch.onnx.export(StepGraph(policy).eval(), example, input_names=list(INPUT_NAMES),
                                output_names=list(OUTPUT_NAMES), opset_version=OPSET, dynamo=True, verbose=False)
    program.model.metadata_props.update({"format": ONNX_FORMAT, "provenance": json.dumps(asdict(info))})
    program.save(out, external_data=False)


def export_onnx(weights: Path, out: Path) -> ExportResult:
    """The checkpoint at weights as an ONNX graph at out, written only once it agrees with torch.

    Raises:
        TrainingError: when onnxruntime and torch differ by more than EXPORT_TOLERANCE.
    """
    policy, info = load_policy(weights)
    with staged(out) as partial:
        export_graph(policy, info, partial)
        difference = max_abs_difference(OnnxPolicy(partial), TorchPolicy(policy))
        if difference > EXPORT_TOLERANCE:
            raise TrainingError(f"the ONNX export of {weights} differs from torch by {difference:.2e} "
                                f"(> {EXPORT_TOLERANCE:.0e}); nothing was written to {out}. Report the torch and "
                                f"onnxscript versions, or run the .pt checkpoint on torch")
        megabytes = partial.stat().st_size / 1e6
    return ExportResult(out, megabytes, difference)
