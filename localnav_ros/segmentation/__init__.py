"""Semantic segmentation on the robot: a transformers model's classes mapped into the builder's label space.

The segmenter node publishes these labels as a mono16 image on /localnav/semantics; in the
simulator the renderer's ground-truth labels take its place.
"""

from localnav_ros.segmentation.errors import SegmentationError
from localnav_ros.segmentation.label_mapping import LabelMapping, build_label_mapping, load_mapping_table, normalise_name
from localnav_ros.segmentation.model import DEFAULT_MAPPING, SegmenterConfig, SemanticSegmenter

__all__ = [
    "DEFAULT_MAPPING",
    "LabelMapping",
    "SegmentationError",
    "SegmenterConfig",
    "SemanticSegmenter",
    "build_label_mapping",
    "load_mapping_table",
    "normalise_name",
]
