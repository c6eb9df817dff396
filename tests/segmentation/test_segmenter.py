"""The segmenter on tiny random models: local loading only, label-space output of the frame's size."""

import numpy as np
import pytest
from tiny_models import EXPECTED_LUT

from localnav_ros.msgs import header, image_to_numpy, numpy_to_image
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.segmentation import SegmentationError, SegmenterConfig, SemanticSegmenter
from localnav_ros.vocab import load_labelspace

S = 1_000_000_000
LABEL_SPACE_IDS = set(load_labelspace().names)


def rgb_frame(stamp_ns: int, seed: int = 0):
    bgra = np.random.default_rng(seed).integers(0, 256, (360, 640, 4), dtype=np.uint8)
    return numpy_to_image(bgra, "bgra8", header(stamp_ns, "zed_left_camera_frame_optical"))


def test_a_directory_without_a_model_is_refused_without_download(tmp_path):
    with pytest.raises(SegmentationError, match="has no config.json.*are ever downloaded"):
        SemanticSegmenter.load(SegmenterConfig(model_path=str(tmp_path / "facebook/mask2former-swin-tiny-ade")))


def test_mask2former_labels_a_frame_in_the_label_space(tiny_mask2former_dir):
    segmenter = SemanticSegmenter.load(SegmenterConfig(model_path=str(tiny_mask2former_dir)))
    labels = segmenter.segment(np.random.default_rng(1).integers(0, 256, (360, 640, 3), dtype=np.uint8))
    assert segmenter.mapping.lut.tolist() == EXPECTED_LUT
    assert labels.shape == (360, 640) and labels.dtype == np.uint16
    assert set(np.unique(labels).tolist()) <= set(EXPECTED_LUT)


def test_the_node_publishes_mono16_labels_with_the_frame_header_and_skips_frames_too_close(tiny_segformer_dir):
    from nodes.segmenter import SegmenterNode

    runtime = InProcessRuntime()
    node = SegmenterNode(runtime, model_path=str(tiny_segformer_dir), max_rate_hz=2.0)
    out = []
    runtime.subscribe("/localnav/semantics", out.append)
    for i, stamp_ns in enumerate((1 * S, 1 * S + S // 10, 2 * S)):
        runtime.publish("/zed/zed_node/rgb/color/rect/image", rgb_frame(stamp_ns, seed=i), stamp_ns)
    runtime.spin_until(3 * S)

    assert node.segmenter.mapping.lut.tolist() == EXPECTED_LUT
    assert [m.header.stamp.sec for m in out] == [1, 2]
    assert node.counts == {"published": 2, "skipped": 1}
    labels = image_to_numpy(out[0])
    assert out[0].encoding == "mono16" and out[0].header.frame_id == "zed_left_camera_frame_optical"
    assert labels.shape == (360, 640)
    assert set(np.unique(labels).tolist()) <= set(EXPECTED_LUT) <= LABEL_SPACE_IDS


def test_the_node_drops_a_frame_it_cannot_decode(tiny_segformer_dir):
    from nodes.segmenter import SegmenterNode

    runtime = InProcessRuntime()
    node = SegmenterNode(runtime, model_path=str(tiny_segformer_dir))
    out = []
    runtime.subscribe("/localnav/semantics", out.append)
    depth_like = numpy_to_image(np.ones((4, 4), np.float32), "32FC1", header(S, "cam"))
    runtime.publish("/zed/zed_node/rgb/color/rect/image", depth_like, S)
    runtime.spin_until(2 * S)
    assert out == [] and node.counts == {"dropped": 1}
