"""Tiny segmentation models on disk for the segmenter tests (built by tiny_models.py)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from tiny_models import save_tiny_mask2former, save_tiny_segformer  # noqa: E402


@pytest.fixture(scope="session")
def tiny_segformer_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("transformers")
    return save_tiny_segformer(tmp_path_factory.mktemp("segformer"))


@pytest.fixture(scope="session")
def tiny_mask2former_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("transformers")
    pytest.importorskip("scipy", reason="transformers' Mask2FormerForUniversalSegmentation needs scipy (its loss)")
    return save_tiny_mask2former(tmp_path_factory.mktemp("mask2former"))
