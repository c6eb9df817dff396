import numpy as np
import pytest

from localnav_ros.msgs import MsgError, header, image_to_numpy, make, numpy_to_image
from localnav_ros.msgs.compressed import compress_colour, compress_depth, decompress


def test_metric_depth_survives_compressed_depth_within_its_inverse_depth_quantisation():
    depth = np.array([[0.5, 1.0, 3.0, 9.5, 19.0, np.nan, np.inf, -np.inf]], np.float32)
    msg = compress_depth(numpy_to_image(depth, "32FC1", header(5, "cam")))
    assert msg.format == "32FC1; compressedDepth png" and msg.header.stamp.nanosec == 5
    back = image_to_numpy(decompress(msg))
    finite = np.isfinite(depth)
    # Step of the quantised inverse depth: z^2 / A with A = 100 * 101.
    np.testing.assert_allclose(back[finite], depth[finite], atol=float(np.nanmax(depth[finite] ** 2 / 10100)) + 1e-4)
    assert np.isnan(back[~finite]).all()


def test_millimetre_depth_is_stored_losslessly():
    depth = np.array([[0, 1234, 65000]], np.uint16)
    back = decompress(compress_depth(numpy_to_image(depth, "16UC1", header(0, ""))))
    assert back.encoding == "16UC1"
    np.testing.assert_array_equal(image_to_numpy(back), depth)


def test_colour_images_round_trip_through_png_exactly_and_jpeg_closely():
    rng = np.random.default_rng(0)
    bgra = np.concatenate([rng.integers(0, 255, (20, 30, 3), np.uint8), np.full((20, 30, 1), 255, np.uint8)], axis=2)
    msg = numpy_to_image(bgra, "bgra8", header(0, ""))
    np.testing.assert_array_equal(image_to_numpy(decompress(compress_colour(msg, "png"))), bgra[..., :3])
    smooth = np.zeros((40, 60, 4), np.uint8)
    smooth[..., 1] = 120
    jpeg = image_to_numpy(decompress(compress_colour(numpy_to_image(smooth, "bgra8", header(0, "")), "jpeg")))
    assert np.abs(jpeg.astype(int) - smooth[..., :3]).max() <= 3


def test_garbage_is_a_clear_error():
    with pytest.raises(MsgError, match="does not decode"):
        decompress(make("sensor_msgs/msg/CompressedImage", format="jpeg", data=np.arange(50, dtype=np.uint8)))
    with pytest.raises(MsgError, match="has no payload"):
        decompress(make("sensor_msgs/msg/CompressedImage", format="32FC1; compressedDepth png", data=np.zeros(4, np.uint8)))
