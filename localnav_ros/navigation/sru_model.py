"""The deployable SRU planner: load a checkpoint, check its contract, step it, reset it.

Input/output contract, checked at load by a dummy forward pass:
  depth_m   (H, W) float32 metres, any H >= 40, W >= 64 (ZED 32FC1; NaN/+-inf allowed)
  state     (16,) float32, see localnav_ros.navigation.sru_state
  returns   (3,) float32 command (vx m/s, vy m/s, wz rad/s), |.| <= [1.5, 1.0, 1.0]
The wrapper owns the recurrent (h, c) state; call reset() on every new goal, since memory of
the previous goal's approach misleads the next one.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from localnav_ros.navigation.sru_errors import NavigationError
from localnav_ros.navigation.sru_policy import STATE_SIZE, SruPolicy, SruPolicyConfig
from localnav_ros.navigation.vae import DEPTH_SHAPE, LATENT_SHAPE, preprocess_depth

logger = logging.getLogger(__name__)

CHECKPOINT_FORMAT = "localnav-sru-policy/1"
DEFAULT_WEIGHTS = Path(__file__).resolve().parent / "weights" / "sru_policy.pt"


@dataclass(frozen=True)
class CheckpointInfo:
    """What a checkpoint says about where it came from."""

    config: SruPolicyConfig
    seed: int
    step: int
    source_revision: str
    train_config: dict


def save_checkpoint(path: Path, policy: SruPolicy, *, seed: int, step: int, source_revision: str,
                    train_config: dict) -> None:
    """Write the policy with everything needed to reproduce it (config, seed, step, revision)."""
    torch.save({"format": CHECKPOINT_FORMAT, "config": policy.config.to_dict(),
                "state_dict": {k: v.detach().clone() for k, v in policy.state_dict().items()},
                "seed": seed, "step": step, "source_revision": source_revision,
                "train_config": train_config}, path)


def load_policy(path: Path) -> tuple[SruPolicy, CheckpointInfo]:
    """Policy module (eval mode) and its provenance from a checkpoint file."""
    if not Path(path).is_file():
        raise NavigationError(f"SRU checkpoint {path} does not exist; train one with scripts/train_sru.py")
    blob = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(blob, dict) or blob.get("format") != CHECKPOINT_FORMAT:
        found = blob.get("format") if isinstance(blob, dict) else type(blob).__name__
        raise NavigationError(f"{path} is not an SRU checkpoint (format {found!r}, expected "
                              f"{CHECKPOINT_FORMAT!r}); re-export it with scripts/train_sru.py")
    config = SruPolicyConfig.from_dict(blob["config"])
    policy = SruPolicy(config)
    try:
        policy.load_state_dict(blob["state_dict"])
    except RuntimeError as err:
        raise NavigationError(f"{path}: weights do not match config {config}: {err}") from err
    policy.eval()
    info = CheckpointInfo(config, int(blob["seed"]), int(blob["step"]), str(blob["source_revision"]),
                          dict(blob["train_config"]))
    return policy, info


class SruPlanner:
    """Stateful policy runner for one robot; see the module docstring for the I/O contract."""

    def __init__(self, policy: SruPolicy, info: CheckpointInfo | None = None, warmup_steps: int = 3) -> None:
        self.policy = policy.eval()
        self.info = info
        self._check_contract()
        self.reset()
        for _ in range(warmup_steps):
            self.step(np.full(DEPTH_SHAPE, 2.0, np.float32), np.zeros(STATE_SIZE, np.float32))
        self.reset()

    @classmethod
    def load(cls, path: Path = DEFAULT_WEIGHTS) -> "SruPlanner":
        """Planner from a checkpoint file (the shipped weights by default)."""
        policy, info = load_policy(path)
        logger.info("loaded SRU policy %s (hidden %d, step %d, seed %d, revision %s)", path,
                    info.config.hidden_size, info.step, info.seed, info.source_revision)
        return cls(policy, info)

    def _check_contract(self) -> None:
        with torch.no_grad():
            latent = self.policy.encode(torch.zeros(1, 1, *DEPTH_SHAPE))
            if tuple(latent.shape[1:]) != LATENT_SHAPE:
                raise NavigationError(f"encoder gives latent {tuple(latent.shape[1:])}, expected {LATENT_SHAPE}")
            command, (h, c) = self.policy.step(latent, torch.zeros(1, STATE_SIZE), self.policy.initial_state(1))
        hidden = self.policy.config.hidden_size
        if command.shape != (1, 3) or h.shape != (1, hidden) or c.shape != (1, hidden):
            raise NavigationError(f"policy step gives command {tuple(command.shape)}, h {tuple(h.shape)}, "
                                  f"c {tuple(c.shape)}; expected (1, 3) and (1, {hidden}) x 2")

    def reset(self) -> None:
        """Forget the recurrent state (on a new goal)."""
        self._hc = self.policy.initial_state(1)

    def step(self, depth_m: np.ndarray, state: np.ndarray) -> np.ndarray:
        """Command (3,) for one depth image in metres and one state vector (16,)."""
        state = np.asarray(state, dtype=np.float32)
        if state.shape != (STATE_SIZE,):
            raise NavigationError(f"state has shape {state.shape}; expected ({STATE_SIZE},), see sru_state")
        depth = preprocess_depth(depth_m)
        with torch.no_grad():
            latent = self.policy.encode(torch.from_numpy(depth)[None, None])
            command, self._hc = self.policy.step(latent, torch.from_numpy(state)[None], self._hc)
        return command[0].numpy().astype(np.float32)
