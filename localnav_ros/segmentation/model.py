"""A transformers semantic-segmentation model (Mask2Former class, as the paper) on RGB frames.

Contract, checked at load by one forward pass on a small black frame:
  input   (H, W, 3) uint8 RGB, any size (the image processor resizes)
  output  (H, W) uint16 label-space indices, the input's size (mapped through LabelMapping)
Weights load from a local directory only (`local_files_only=True`): a robot has no hub, and a
run must never fetch anything. The directory is what `save_pretrained` writes for the model and
its image processor (config.json, model.safetensors, preprocessor_config.json). transformers and
torch are imported lazily so the rest of the project does not pay for them.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from localnav_ros.paths import CONFIG_DIR
from localnav_ros.segmentation.errors import SegmentationError
from localnav_ros.segmentation.label_mapping import LabelMapping, build_label_mapping, load_mapping_table
from localnav_ros.vocab import DEFAULT_LABELSPACE, load_labelspace

_log = logging.getLogger(__name__)

DEFAULT_MAPPING = CONFIG_DIR / "segmentation" / "ade20k_to_mpcat40.yaml"
"""The ADE20K -> mpcat40 table, for the ADE20K-trained Mask2Former checkpoints."""


@dataclass(frozen=True)
class SegmenterConfig:
    """Where the model, its label mapping and the label space live, and how to run it.

    Attributes:
        model_path: directory written by `save_pretrained` (model + image processor).
        mapping_path: YAML `mapping:` table of model class name -> label-space name ("" = names only).
        labelspace_path: Hydra label-space YAML the builder reads (mpcat40 by default).
        fallback_label: label-space name of every class the table does not map.
        device: torch device ("cpu", "cuda", "cuda:0").
        num_threads: torch CPU threads; 0 leaves torch's default.
    """

    model_path: str
    mapping_path: str = str(DEFAULT_MAPPING)
    labelspace_path: str = str(DEFAULT_LABELSPACE)
    fallback_label: str = "void"
    device: str = "cpu"
    num_threads: int = 0


def _transformers() -> Any:
    try:
        import torch
        import transformers
    except ImportError as exc:
        raise ImportError(
            "the segmenter needs transformers and torch: pip install 'localnav-ros[training]' "
            "(Mask2Former also needs scipy)"
        ) from exc
    return torch, transformers


def _model_class(transformers: Any, config: Any) -> Any:
    """The Auto class that knows this config: universal (Mask2Former, MaskFormer, OneFormer) or semantic."""
    for auto in (transformers.AutoModelForUniversalSegmentation, transformers.AutoModelForSemanticSegmentation):
        if type(config) in auto._model_mapping:
            return auto
    raise SegmentationError(
        f"model type {config.model_type!r} is not a transformers segmentation model; export a Mask2Former "
        "(or another AutoModelForUniversalSegmentation / AutoModelForSemanticSegmentation) with save_pretrained"
    )


class SemanticSegmenter:
    """Runs one segmentation model; see the module docstring for the contract."""

    def __init__(self, model: Any, processor: Any, mapping: LabelMapping, device: str = "cpu") -> None:
        self.model, self.processor, self.mapping, self.device = model, processor, mapping, device
        self._check_contract()

    @classmethod
    def load(cls, config: SegmenterConfig) -> SemanticSegmenter:
        """The segmenter of config.model_path; never downloads.

        Raises SegmentationError for a missing directory, a non-segmentation model or a mapping
        table that does not fit the label space.
        """
        path = Path(config.model_path)
        if not config.model_path or not (path / "config.json").is_file():
            raise SegmentationError(
                f"segmentation model directory {config.model_path!r} has no config.json; export the model "
                "and its image processor there with save_pretrained (no weights are ever downloaded)"
            )
        torch, transformers = _transformers()
        if config.num_threads > 0:
            torch.set_num_threads(config.num_threads)
        model_config = transformers.AutoConfig.from_pretrained(path, local_files_only=True)
        model = _model_class(transformers, model_config).from_pretrained(path, local_files_only=True)
        processor = transformers.AutoImageProcessor.from_pretrained(path, local_files_only=True)
        table = load_mapping_table(config.mapping_path) if config.mapping_path else {}
        mapping = build_label_mapping(model.config.id2label, load_labelspace(config.labelspace_path), table,
                                      config.fallback_label)
        if mapping.unmapped:
            _log.info("%d of %d model classes fall to %r: %s", len(mapping.unmapped), mapping.lut.size,
                      config.fallback_label, ", ".join(mapping.unmapped))
        return cls(model.to(config.device).eval(), processor, mapping, config.device)

    def _check_contract(self) -> None:
        labels = self.segment(np.zeros((32, 48, 3), np.uint8))
        if labels.shape != (32, 48) or labels.dtype != np.uint16:
            raise SegmentationError(f"model gives labels {labels.shape} {labels.dtype}, expected (32, 48) uint16")

    def class_ids(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W) model class ids of an (H, W, 3) uint8 RGB frame."""
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise SegmentationError(f"expected an (H, W, 3) uint8 RGB frame, got {rgb.shape} {rgb.dtype}")
        torch, _ = _transformers()
        inputs = self.processor(images=rgb, return_tensors="pt").to(self.device)
        with torch.inference_mode():
            outputs = self.model(**inputs)
        height, width = rgb.shape[:2]
        (ids,) = self.processor.post_process_semantic_segmentation(outputs, target_sizes=[(height, width)])
        return ids.cpu().numpy()

    def segment(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W) uint16 label-space indices of an (H, W, 3) uint8 RGB frame."""
        return self.mapping.apply(self.class_ids(rgb))
