"""Tiny randomly initialised segmentation models saved with save_pretrained, as a user exports a real one.

Shared by tests/segmentation and tests/deploy (which constructs the segmenter node per platform).
"""

from pathlib import Path

ID2LABEL = {0: "chair", 1: "armchair", 2: "windowpane, window", 3: "spaceship"}
"""Model classes: one mpcat40 name, two the ADE20K table renames, one nothing maps (-> void)."""
EXPECTED_LUT = [3, 3, 9, 0]
"""chair, chair, window, void in localnav_mpcat40."""


def _labels() -> dict:
    return {"id2label": dict(ID2LABEL), "label2id": {v: k for k, v in ID2LABEL.items()}}


def save_tiny_segformer(path: Path) -> Path:
    """A two-stage Segformer (a few thousand weights) and its image processor in path."""
    import torch
    import transformers

    torch.manual_seed(0)
    config = transformers.SegformerConfig(
        num_encoder_blocks=2, depths=[1, 1], sr_ratios=[2, 1], hidden_sizes=[8, 16], patch_sizes=[7, 3],
        strides=[4, 2], num_attention_heads=[1, 1], mlp_ratios=[2, 2], decoder_hidden_size=16, **_labels(),
    )
    transformers.SegformerForSemanticSegmentation(config).save_pretrained(path)
    transformers.SegformerImageProcessor(size={"height": 64, "width": 64}).save_pretrained(path)
    return path


def save_tiny_mask2former(path: Path) -> Path:
    """A Mask2Former with a one-block-per-stage Swin backbone and 8 queries, and its image processor, in path."""
    import torch
    import transformers

    torch.manual_seed(0)
    backbone = transformers.SwinConfig(
        image_size=64, patch_size=4, embed_dim=16, depths=[1, 1, 1, 1], num_heads=[1, 1, 1, 1], window_size=2,
        out_features=["stage1", "stage2", "stage3", "stage4"],
    )
    config = transformers.Mask2FormerConfig(
        backbone_config=backbone, use_pretrained_backbone=False, hidden_dim=32, mask_feature_size=32,
        feature_size=32, encoder_layers=1, decoder_layers=2, num_attention_heads=2, encoder_feedforward_dim=32,
        dim_feedforward=32, num_queries=8, common_stride=4, **_labels(),
    )
    transformers.Mask2FormerForUniversalSegmentation(config).save_pretrained(path)
    transformers.Mask2FormerImageProcessor(size={"height": 64, "width": 64}).save_pretrained(path)
    return path
