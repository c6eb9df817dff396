"""The SRU policy without torch: numpy depth preprocessing and the exported graph on onnxruntime.

This is what the robot runs when the sru_planner's weights_path names an .onnx file (made by
`localnav train sru-export`), as ETH's sru-robot-deployment runs its policy: the preprocessing
stays numpy and one graph does the rest of a step, encoder to command, with the recurrent state
passed in and out:

    inputs   depth (1, 1, 40, 64) float32, normalised (preprocess_depth)
             state (1, 16) float32, see localnav_ros.planner.state
             h, c  (1, H) float32, the SRU cell's hidden and cell state (zeros on a new goal)
    outputs  command (1, 3) float32 (vx m/s, vy m/s, wz rad/s), h_next, c_next (1, H)

The preprocessing (planner.depth) and the state layout (planner.state) are the torch policy's
own, shared through torch-free modules. Nothing here imports torch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from localnav_ros.planner.depth import DEPTH_SHAPE
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.state import STATE_SIZE

ONNX_FORMAT = "localnav-sru-onnx/1"
"""The exported graph's metadata `format`; a graph without it was not made by sru-export."""
INPUT_NAMES = ("depth", "state", "h", "c")
OUTPUT_NAMES = ("command", "h_next", "c_next")
CONTRACT = "depth (1, 1, 40, 64), state (1, 16), h (1, H), c (1, H) -> command (1, 3), h_next (1, H), c_next (1, H)"
EXPORT_HINT = "export one with `localnav train sru-export --weights CHECKPOINT.pt --out PLANNER.onnx`"


def io_shapes(hidden_size: int) -> dict[str, tuple[int, ...]]:
    """The graph's input and output shapes by name, for a cell of hidden_size."""
    cell = (1, hidden_size)
    return {"depth": (1, 1, *DEPTH_SHAPE), "state": (1, STATE_SIZE), "h": cell, "c": cell,
            "command": (1, 3), "h_next": cell, "c_next": cell}


class OnnxPolicy:
    """An exported SRU policy on onnxruntime's CPU provider; see the module docstring for the graph.

    Args:
        path: the .onnx file.
        threads: onnxruntime's intra-op threads; a step takes well under a millisecond, so a
            second thread mostly waits, on a core the other nodes need.

    Raises:
        PlannerError: for a missing file, one onnxruntime cannot load, or a graph whose metadata,
            input or output names or shapes break the contract.
    """

    def __init__(self, path: Path, threads: int = 1) -> None:
        import onnxruntime as ort

        if not Path(path).is_file():
            raise PlannerError(f"ONNX planner {path} does not exist; {EXPORT_HINT}")
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises its own Fail/InvalidGraph/... types
            raise PlannerError(f"onnxruntime cannot load {path}: {err}; {EXPORT_HINT}") from err
        self.metadata = dict(self.session.get_modelmeta().custom_metadata_map)
        if self.metadata.get("format") != ONNX_FORMAT:
            raise PlannerError(f"{path} is not an SRU planner export (metadata format "
                               f"{self.metadata.get('format')!r}, expected {ONNX_FORMAT!r}); {EXPORT_HINT}")
        self.hidden_size = self._check_signature(path)
        self._shapes = io_shapes(self.hidden_size)

    def _check_signature(self, path: Path) -> int:
        """The graph's hidden size H, after checking its inputs and outputs against the contract."""
        inputs, outputs = self.session.get_inputs(), self.session.get_outputs()
        found = {arg.name: (tuple(arg.shape), arg.type) for arg in (*inputs, *outputs)}
        h_shape = found.get("h", ((),))[0]
        hidden = h_shape[-1] if len(h_shape) == 2 and isinstance(h_shape[-1], int) else 0
        expected = {name: (shape, "tensor(float)") for name, shape in io_shapes(hidden).items()}
        order = (tuple(arg.name for arg in inputs), tuple(arg.name for arg in outputs))
        if order != (INPUT_NAMES, OUTPUT_NAMES) or found != expected:
            raise PlannerError(f"{path} has inputs and outputs {found}; expected float tensors {CONTRACT}; "
                               f"{EXPORT_HINT}")
        return hidden

    def run(self, depth: np.ndarray, state: np.ndarray, h: np.ndarray,
            c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One step: the graph's inputs (shapes in the module docstring) -> command, h_next, c_next."""
        feeds = dict(zip(INPUT_NAMES, (depth, state, h, c)))
        for name, array in feeds.items():
            if array.shape != self._shapes[name] or array.dtype != np.float32:
                raise PlannerError(f"ONNX planner input {name!r} is {array.dtype} {array.shape}; expected float32 "
                                   f"{self._shapes[name]} (depth from preprocess_depth, batch of one)")
        command, h_next, c_next = self.session.run(OUTPUT_NAMES, feeds)
        return command, h_next, c_next
