"""The deployable SRU planner: load a policy file, check its contract, step it, reset it.

Input/output contract, checked at load by a dummy forward pass:
  depth_m   (H, W) float32 metres, any H >= 40, W >= 64 (ZED 32FC1; NaN/+-inf allowed)
  state     (16,) float32, see localnav_ros.planner.state
  returns   (3,) float32 command (vx m/s, vy m/s, wz rad/s), |.| <= [1.5, 1.0, 1.0]
The wrapper owns the recurrent (h, c) state, each (1, H) float32; call reset() on every new
goal, since memory of the previous goal's approach misleads the next one.

Two runtimes step the network behind one interface (PolicyRuntime: depth (1, 1, 40, 64)
normalised, state (1, 16), h, c (1, H) -> command (1, 3), h, c, all numpy float32): a .pt
checkpoint runs on torch (TorchPolicy, for training and the simulator), an .onnx export on
onnxruntime (planner.onnx_policy, for the robot). SruPlanner.load picks one by the file's suffix;
torch is imported only for a .pt file, so it is a training-time dependency of the planner.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from localnav_ros.planner.depth import DEPTH_SHAPE, preprocess_depth
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.onnx_policy import EXPORT_HINT, OnnxPolicy
from localnav_ros.planner.state import STATE_SIZE

if TYPE_CHECKING:
    from localnav_ros.planner.policy import SruPolicy

logger = logging.getLogger(__name__)

CHECKPOINT_FORMAT = "localnav-sru-policy/1"
DEFAULT_WEIGHTS = Path(__file__).resolve().parent / "weights" / "sru_policy.pt"


@dataclass(frozen=True)
class CheckpointInfo:
    """What a checkpoint (or the export made from it) says about where it came from; config is
    SruPolicyConfig.to_dict(), kept plain so that reading it needs no torch."""

    config: dict
    seed: int
    step: int
    source_revision: str
    train_config: dict

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "CheckpointInfo":
        """From a checkpoint's entries or an export's provenance metadata (the same keys)."""
        return cls(dict(d["config"]), int(d["seed"]), int(d["step"]), str(d["source_revision"]),
                   dict(d["train_config"]))


def save_checkpoint(path: Path, policy: SruPolicy, *, seed: int, step: int, source_revision: str,
                    train_config: dict) -> None:
    """Write the policy with everything needed to reproduce it (config, seed, step, revision)."""
    import torch

    torch.save({"format": CHECKPOINT_FORMAT, "config": policy.config.to_dict(),
                "state_dict": {k: v.detach().clone() for k, v in policy.state_dict().items()},
                "seed": seed, "step": step, "source_revision": source_revision,
                "train_config": train_config}, path)


def load_policy(path: Path) -> tuple[SruPolicy, CheckpointInfo]:
    """Policy module (eval mode) and its provenance from a checkpoint file."""
    import torch

    from localnav_ros.planner.policy import SruPolicy, SruPolicyConfig

    if not Path(path).is_file():
        raise PlannerError(f"SRU checkpoint {path} does not exist; train one with scripts/train_sru.py")
    blob = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(blob, dict) or blob.get("format") != CHECKPOINT_FORMAT:
        found = blob.get("format") if isinstance(blob, dict) else type(blob).__name__
        raise PlannerError(f"{path} is not an SRU checkpoint (format {found!r}, expected "
                              f"{CHECKPOINT_FORMAT!r}); re-export it with scripts/train_sru.py")
    config = SruPolicyConfig.from_dict(blob["config"])
    policy = SruPolicy(config)
    try:
        policy.load_state_dict(blob["state_dict"])
    except RuntimeError as err:
        raise PlannerError(f"{path}: weights do not match config {config}: {err}") from err
    policy.eval()
    return policy, CheckpointInfo.from_dict(blob)


class PolicyRuntime(Protocol):
    """One network step on preprocessed numpy arrays; shapes in the module docstring."""

    hidden_size: int

    def run(self, depth: np.ndarray, state: np.ndarray, h: np.ndarray,
            c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


class TorchPolicy:
    """An SruPolicy module as a PolicyRuntime (the arrays are shared with torch, not copied)."""

    def __init__(self, policy: SruPolicy) -> None:
        import torch

        from localnav_ros.planner.policy import LATENT_SHAPE

        self.module = policy.eval()
        self.hidden_size = policy.config.hidden_size
        with torch.no_grad():
            latent = policy.encode(torch.zeros(1, 1, *DEPTH_SHAPE))
        if tuple(latent.shape[1:]) != LATENT_SHAPE:
            raise PlannerError(f"encoder gives latent {tuple(latent.shape[1:])}, expected {LATENT_SHAPE}")

    def run(self, depth: np.ndarray, state: np.ndarray, h: np.ndarray,
            c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One step of the module: encode the depth, then step the attention, cell and actor."""
        import torch

        with torch.no_grad():
            latent = self.module.encode(torch.from_numpy(depth))
            command, (h_next, c_next) = self.module.step(latent, torch.from_numpy(state),
                                                         (torch.from_numpy(h), torch.from_numpy(c)))
        return command.numpy(), h_next.numpy(), c_next.numpy()


def _torch_runtime(path: Path) -> tuple[PolicyRuntime, CheckpointInfo]:
    policy, info = load_policy(path)
    return TorchPolicy(policy), info


def _onnx_runtime(path: Path) -> tuple[PolicyRuntime, CheckpointInfo]:
    policy = OnnxPolicy(path)
    try:
        info = CheckpointInfo.from_dict(json.loads(policy.metadata["provenance"]))
    except (KeyError, TypeError, ValueError) as err:
        raise PlannerError(f"{path} lacks the provenance of the checkpoint it was exported from ({err!r}); "
                           f"{EXPORT_HINT}") from err
    return policy, info


RUNTIMES = {".pt": ("torch", _torch_runtime), ".onnx": ("onnxruntime", _onnx_runtime)}
"""Policy file suffix -> (runtime name, loader)."""


class SruPlanner:
    """Stateful policy runner for one robot on a PolicyRuntime (TorchPolicy or OnnxPolicy); see the
    module docstring for the I/O contract."""

    def __init__(self, runtime: PolicyRuntime, info: CheckpointInfo | None = None, warmup_steps: int = 3) -> None:
        self.runtime = runtime
        self.info = info
        self._check_contract()
        self.reset()
        for _ in range(warmup_steps):
            self.step(np.full(DEPTH_SHAPE, 2.0, np.float32), np.zeros(STATE_SIZE, np.float32))
        self.reset()

    @classmethod
    def load(cls, path: Path = DEFAULT_WEIGHTS) -> "SruPlanner":
        """Planner from a policy file (the shipped weights by default): a .pt checkpoint runs on
        torch, an .onnx export (`localnav train sru-export`) on onnxruntime."""
        suffix = Path(path).suffix
        if suffix not in RUNTIMES:
            raise PlannerError(f"SRU policy {path} has suffix {suffix!r}; expected one of {sorted(RUNTIMES)} "
                               f"(a torch checkpoint, or an ONNX export for onnxruntime)")
        name, load_runtime = RUNTIMES[suffix]
        runtime, info = load_runtime(Path(path))
        logger.info("loaded SRU policy %s on %s (hidden %d, step %d, seed %d, revision %s)", path, name,
                    runtime.hidden_size, info.step, info.seed, info.source_revision)
        return cls(runtime, info)

    def _check_contract(self) -> None:
        hidden = self.runtime.hidden_size
        zeros = np.zeros((1, hidden), np.float32)
        command, h, c = self.runtime.run(np.zeros((1, 1, *DEPTH_SHAPE), np.float32),
                                         np.zeros((1, STATE_SIZE), np.float32), zeros, zeros.copy())
        if command.shape != (1, 3) or h.shape != (1, hidden) or c.shape != (1, hidden):
            raise PlannerError(f"policy step gives command {command.shape}, h {h.shape}, c {c.shape}; "
                               f"expected (1, 3) and (1, {hidden}) x 2")

    def reset(self) -> None:
        """Forget the recurrent state (on a new goal)."""
        self._h = np.zeros((1, self.runtime.hidden_size), np.float32)
        self._c = np.zeros((1, self.runtime.hidden_size), np.float32)

    def step(self, depth_m: np.ndarray, state: np.ndarray) -> np.ndarray:
        """Command (3,) for one depth image in metres and one state vector (16,)."""
        state = np.asarray(state, dtype=np.float32)
        if state.shape != (STATE_SIZE,):
            raise PlannerError(f"state has shape {state.shape}; expected ({STATE_SIZE},), see localnav_ros.planner.state")
        depth = preprocess_depth(depth_m)
        command, self._h, self._c = self.runtime.run(depth[None, None], state[None], self._h, self._c)
        return command[0].astype(np.float32)
