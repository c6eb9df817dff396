"""Cache entries written so that several processes may fill the same one at once.

Two SFT runs started side by side both find the embedded base missing and materialise it;
with a shared staging folder the second one failed mid-write. Each writer now
stages in a private folder and renames it into place: the first rename wins, a later writer
finds the entry there and drops its copy, and no reader ever sees a half-written entry.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["publish_folder"]

logger = logging.getLogger(__name__)


def publish_folder(out_dir: Path, write: Callable[[Path], None]) -> Path:
    """Fill out_dir by calling write(staging) on a private folder beside it, then renaming it.

    Raises:
        Whatever write raises (nothing is left behind), or OSError when the rename fails and no
        other process has published out_dir.
    """
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f"{out_dir.name}.partial-", dir=out_dir.parent))
    try:
        write(staging)
        try:
            staging.rename(out_dir)
        except OSError:
            if not out_dir.is_dir():
                raise
            logger.info("%s was published by another process meanwhile; keeping that one", out_dir)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out_dir
