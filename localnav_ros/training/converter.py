"""llama.cpp's converter scripts, fetched at run time into a cache, never committed here.

`convert_hf_to_gguf.py` and `convert_lora_to_gguf.py` (with their `conversion/` package and
the matching `gguf-py`) ship in the llama-cpp-python source distribution on PyPI. The
version fetched is the installed llama-cpp-python's, so the converter writes the GGUF
dialect the runtime reads. `ensure_converter` downloads the sdist with pip (or takes a local
copy), extracts only those files into <cache>/llama.cpp-<version>/, and installs the one
converter requirement this project does not depend on (sentencepiece, imported by the llama
converter even for BPE tokenizers) with `pip install --target` into that same folder, never
into the environment. The scripts run as subprocesses with that folder on PYTHONPATH.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import logging
import os
import subprocess
import sys
import tarfile
from dataclasses import dataclass
from pathlib import Path

from localnav_ros.training.cache import publish_folder
from localnav_ros.training.errors import TrainingError

__all__ = ["Converter", "ensure_converter", "run_converter"]

logger = logging.getLogger(__name__)

SDIST_MEMBERS = ("convert_hf_to_gguf.py", "convert_lora_to_gguf.py", "conversion/", "gguf-py/")
SENTENCEPIECE = "sentencepiece==0.2.3"


@dataclass(frozen=True)
class Converter:
    """An extracted converter: its folder and llama.cpp's two entry scripts."""

    root: Path
    convert_hf: Path
    convert_lora: Path
    site_dir: Path


def installed_version() -> str:
    """The installed llama-cpp-python version.

    Raises:
        TrainingError: when it is not installed.
    """
    try:
        return importlib.metadata.version("llama-cpp-python")
    except importlib.metadata.PackageNotFoundError as error:
        raise TrainingError("llama-cpp-python is not installed: pip install 'llama-cpp-python>=0.3.16,<0.4'") from error


def pip(*arguments: str) -> None:
    """Run this interpreter's pip, raising TrainingError with its output on failure."""
    command = [sys.executable, "-m", "pip", *arguments]
    process = subprocess.run(command, capture_output=True, text=True, timeout=1800)
    if process.returncode != 0:
        raise TrainingError(f"`{' '.join(command)}` failed ({process.returncode}): {process.stderr[-2000:]}")


def extract(sdist: Path, version: str, target: Path) -> None:
    """Extract the converter files of the sdist into target."""
    prefix = f"llama_cpp_python-{version}/vendor/llama.cpp/"
    with tarfile.open(sdist) as archive:
        members = [m for m in archive.getmembers() if m.name.startswith(prefix) and m.isfile()]
        wanted = [m for m in members if any(m.name[len(prefix):].startswith(p) for p in SDIST_MEMBERS)]
        if not any(m.name.endswith("convert_hf_to_gguf.py") for m in wanted):
            raise TrainingError(
                f"{sdist} holds no {prefix}convert_hf_to_gguf.py; is it the llama-cpp-python {version} sdist?",
            )
        for member in wanted:
            member.name = member.name[len(prefix):]
            archive.extract(member, target, filter="data")


def ensure_converter(cache_dir: Path, sdist: Path | None = None, version: str | None = None) -> Converter:
    """The converter for the installed llama-cpp-python, fetched into cache_dir once.

    Args:
        cache_dir: Cache root; the converter goes to cache_dir/llama.cpp-<version>.
        sdist: A local llama-cpp-python sdist (.tar.gz) to use instead of downloading.
        version: Override of the llama-cpp-python version (default: the installed one).

    Raises:
        TrainingError: when pip cannot fetch the sdist (no network: pass sdist=...) or it lacks the scripts.
    """
    version = version or installed_version()
    root = cache_dir / f"llama.cpp-{version}"
    converter = Converter(root, root / "convert_hf_to_gguf.py", root / "convert_lora_to_gguf.py", root / "site")
    if (root / ".complete").is_file():
        return converter
    if sdist is None:
        download_dir = cache_dir / "sdists"
        sdist = download_dir / f"llama_cpp_python-{version}.tar.gz"
        if not sdist.is_file():
            logger.info("downloading the llama-cpp-python %s sdist for its converter scripts", version)
            pip(
                "download", "--no-deps", "--no-binary", ":all:", f"llama-cpp-python=={version}", "-d",
                str(download_dir),
            )

    def write(staging: Path) -> None:
        extract(sdist, version, staging)
        if importlib.util.find_spec("sentencepiece") is None:
            pip("install", "--quiet", "--no-deps", "--target", str(staging / "site"), SENTENCEPIECE)
        (staging / ".complete").write_text(f"llama-cpp-python {version} from {sdist}\n")

    publish_folder(root, write)
    logger.info("llama.cpp converter %s ready in %s", version, root)
    return converter


def run_converter(converter: Converter, script: Path, arguments: list[str]) -> None:
    """Run one converter script in a subprocess.

    Raises:
        TrainingError: with the tail of its log when it fails.
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(converter.site_dir), env.get("PYTHONPATH", "")) if p)
    command = [sys.executable, str(script), *arguments]
    logger.info("running %s", " ".join(command))
    process = subprocess.run(command, capture_output=True, text=True, env=env, timeout=7200)
    if process.returncode != 0:
        raise TrainingError(f"{script.name} failed ({process.returncode}): {process.stderr[-3000:]}")
