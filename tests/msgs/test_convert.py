import numpy as np
import pytest

from localnav_ros.geometry import yaw_to_quat, pose_to_matrix
from localnav_ros.msgs import (
    MsgError, depth_to_metres, deserialize, header, image_to_numpy, image_to_rgb, make,
    matrix_to_pose_msg, ns_to_stamp, numpy_to_image, pose_msg_to_matrix, serialize, stamp_to_ns,
)


def test_stamps_convert_both_ways():
    assert stamp_to_ns(ns_to_stamp(1_700_000_000_123_456_789)) == 1_700_000_000_123_456_789
    stamp = ns_to_stamp(2_500_000_000)
    assert (stamp.sec, stamp.nanosec) == (2, 500_000_000)


def test_images_round_trip_through_cdr_in_every_encoding():
    rng = np.random.default_rng(0)
    cases = {
        "bgra8": rng.integers(0, 255, (3, 5, 4), dtype=np.uint8),
        "rgb8": rng.integers(0, 255, (3, 5, 3), dtype=np.uint8),
        "mono16": rng.integers(0, 65535, (3, 5), dtype=np.uint16),
        "32FC1": rng.random((3, 5), dtype=np.float32),
    }
    for encoding, array in cases.items():
        msg = deserialize(serialize(numpy_to_image(array, encoding, header(1, "cam"))), "sensor_msgs/msg/Image")
        np.testing.assert_array_equal(image_to_numpy(msg), array)


def test_image_rows_with_padding_are_read_by_step():
    data = np.zeros((2, 8), dtype=np.uint8)
    data[:, :3] = [[1, 2, 3], [4, 5, 6]]
    msg = make("sensor_msgs/msg/Image", height=2, width=3, encoding="mono8", step=8, data=data.reshape(-1))
    np.testing.assert_array_equal(image_to_numpy(msg), [[1, 2, 3], [4, 5, 6]])


def test_bgra_becomes_rgb():
    bgra = np.array([[[10, 20, 30, 255]]], dtype=np.uint8)
    np.testing.assert_array_equal(image_to_rgb(numpy_to_image(bgra, "bgra8", header(0, ""))), [[[30, 20, 10]]])


def test_short_buffers_and_unknown_encodings_are_clear_errors():
    msg = make("sensor_msgs/msg/Image", height=10, width=10, encoding="32FC1", step=40, data=np.zeros(8, np.uint8))
    with pytest.raises(MsgError, match="needs 400 bytes"):
        image_to_numpy(msg)
    with pytest.raises(MsgError, match="'yuv422' is not supported"):
        image_to_numpy(make("sensor_msgs/msg/Image", encoding="yuv422"))


def test_depth_in_millimetres_and_metres_gives_metres_with_invalid_as_nan():
    mm = numpy_to_image(np.array([[0, 1500]], dtype=np.uint16), "16UC1", header(0, ""))
    np.testing.assert_allclose(depth_to_metres(mm), [[np.nan, 1.5]], equal_nan=True)
    metres = numpy_to_image(np.array([[np.inf, -np.inf, np.nan, 2.0]], np.float32), "32FC1", header(0, ""))
    np.testing.assert_array_equal(depth_to_metres(metres), [[np.nan, np.nan, np.nan, 2.0]])


def test_pose_messages_and_matrices_agree():
    T = pose_to_matrix((1.0, 2.0, 0.5), tuple(yaw_to_quat(0.7)))
    np.testing.assert_allclose(pose_msg_to_matrix(matrix_to_pose_msg(T)), T, atol=1e-12)
