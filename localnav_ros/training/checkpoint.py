"""Provenance written beside every checkpoint and export: config, step, seed, source revision.

A checkpoint folder without it cannot be reproduced, so every save goes through here.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from localnav_ros.training.config import json_ready

__all__ = ["CHECKPOINT_META", "CheckpointMeta", "read_meta", "write_meta"]

logger = logging.getLogger(__name__)

CHECKPOINT_META = "localnav_checkpoint.json"


@dataclass(frozen=True)
class CheckpointMeta:
    """What made a checkpoint.

    Attributes:
        stage: "sft", "rl", "export" or "quantize".
        step: Optimiser steps done.
        seed: The run's seed.
        git_revision: Source commit, with "-dirty" when the tree had changes; "unknown" outside git.
        config: The stage config as plain values.
        extra: Stage-specific figures (losses, dataset size, base model path ...).
    """

    stage: str
    step: int
    seed: int
    git_revision: str
    config: dict[str, Any]
    extra: dict[str, Any]


def write_meta(folder: Path, meta: CheckpointMeta) -> Path:
    """Write folder/localnav_checkpoint.json."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / CHECKPOINT_META
    path.write_text(json.dumps(json_ready(meta.__dict__), indent=2, sort_keys=True) + "\n")
    logger.info("checkpoint %s: stage %s step %d", folder, meta.stage, meta.step)
    return path


def read_meta(folder: Path) -> CheckpointMeta:
    """Read folder/localnav_checkpoint.json."""
    return CheckpointMeta(**json.loads((folder / CHECKPOINT_META).read_text()))
