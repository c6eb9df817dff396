"""Where the project's files are: the root, its config and message-schema folders, its revision.

One mechanism for every module that reads a shipped file. The root is, in this order:
LOCALNAV_ROOT when set (a deployment that keeps config/ and msg_schemas/ elsewhere); the
checkout this package lies in (a source tree or an editable install); else the folder an install
put them in, share/localnav_ros under its prefix (a wheel: the environment; colcon: the
package's install folder, or an AMENT_PREFIX_PATH entry), see setup.py. Nothing here reads a
file, it only asks which folders exist: importing a module that names a default path costs no
file IO, and a missing file is reported by whoever opens it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["CONFIG_DIR", "PROJECT_ROOT", "SCHEMA_ROOT", "git_revision", "staged"]


def _holds_shared_files(root: Path) -> bool:
    return (root / "config").is_dir() and (root / "msg_schemas").is_dir()


def _installed_shares(package: Path) -> Iterator[Path]:
    """share/localnav_ros under each prefix an install of package may have used: the prefix
    holding it (<prefix>/lib/pythonX.Y/site-packages/localnav_ros), the interpreter's, then
    every AMENT_PREFIX_PATH entry (a sourced colcon workspace)."""
    prefixes = [package.parents[3]] if len(package.parents) > 3 else []
    prefixes += [Path(sys.prefix)] + [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in prefixes:
        yield prefix / "share" / "localnav_ros"


def _root() -> Path:
    configured = os.environ.get("LOCALNAV_ROOT", "")
    if configured:
        return Path(configured).resolve()
    package = Path(__file__).resolve().parent
    if _holds_shared_files(package.parent):
        return package.parent
    return next((share for share in _installed_shares(package) if _holds_shared_files(share)), package.parent)


PROJECT_ROOT = _root()
"""The project root: LOCALNAV_ROOT, else the checkout holding this package, else its installed share folder."""
CONFIG_DIR = PROJECT_ROOT / "config"
"""Parameter files, scenarios, label spaces, training profiles."""
SCHEMA_ROOT = PROJECT_ROOT / "msg_schemas"
"""The interface packages (localnav_msgs, hydra_msgs, unitree_api)."""


def git_revision(root: Path = PROJECT_ROOT, ignore: tuple[str, ...] = ()) -> str:
    """HEAD of the checkout at root, "-dirty" appended when tracked files changed; "unknown" outside git.

    Checkpoints and results record it, so a figure names the code that made it. Changes to the
    paths in ignore (git pathspecs, e.g. the results file a benchmark run writes) do not count.
    """
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, check=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--", ".",
             *(f":(exclude){path}" for path in ignore)],
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


@contextmanager
def staged(path: Path) -> Iterator[Path]:
    """A hidden path beside path to write to, renamed onto path only when the block succeeds.

    A run that fails (a typo in a bag path, a node that does not exist, a crash half-way) then
    leaves the previous outputs as they were instead of an empty or half-written file.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.stem}.partial{path.suffix}")
    _remove(partial)
    try:
        yield partial
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        os.replace(partial, path)
    finally:
        _remove(partial)
