"""Properties of the message layer: CDR round trips of our types, image and depth conversions, codecs.

Messages are drawn field by field from the typestore's own definitions, so a field added to a
.msg file is covered without touching this test. Strings hold no NUL (CDR strings end at one).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from localnav_ros.geometry import matrix_to_quat, pose_to_matrix
from localnav_ros.msgs import (
    depth_to_metres,
    deserialize,
    header,
    image_to_numpy,
    matrix_to_pose_msg,
    ns_to_stamp,
    numpy_to_image,
    pose_msg_to_matrix,
    schema_files,
    serialize,
    stamp_to_ns,
    typestore,
)
from localnav_ros.msgs.compressed import DEPTH_MAX_M, DEPTH_QUANTIZATION, compress_colour, compress_depth, decompress

_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4  # rosbags Nodetype values
_DTYPES = {"bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
           "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
           "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64}
_TEXT = st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=40)
ENCODINGS = {"bgra8": (np.uint8, 4), "rgba8": (np.uint8, 4), "bgr8": (np.uint8, 3), "rgb8": (np.uint8, 3),
             "mono8": (np.uint8, 1), "8UC1": (np.uint8, 1), "mono16": (np.uint16, 1), "16UC1": (np.uint16, 1),
             "32FC1": (np.float32, 1)}


def _scalar(name: str) -> st.SearchStrategy:
    if name == "string":
        return _TEXT
    dtype = np.dtype(_DTYPES[name])
    if dtype.kind == "b":
        return st.booleans()
    if dtype.kind == "f":
        return st.floats(width=dtype.itemsize * 8)  # NaN and +-inf included
    info = np.iinfo(dtype)
    return st.integers(int(info.min), int(info.max))


def _field(nodetype: int, detail) -> st.SearchStrategy:  # noqa: ANN001 - a rosbags field detail
    if nodetype == _BASE:
        return _scalar(detail[0])
    if nodetype == _NAME:
        return messages(detail)
    (subtype, subdetail), length = detail
    size = length if nodetype == _ARRAY else st.integers(0, 6)
    if subtype == _BASE and subdetail[0] in _DTYPES:
        return hnp.arrays(_DTYPES[subdetail[0]], size, elements=_scalar(subdetail[0]))
    if nodetype == _ARRAY:
        return st.lists(_field(subtype, subdetail), min_size=length, max_size=length)
    return st.lists(_field(subtype, subdetail), max_size=3)


def messages(typename: str) -> st.SearchStrategy:
    """Any message of typename, every field drawn from its definition."""
    _, fields = typestore().fielddefs[typename]
    return st.builds(typestore().types[typename], **{name: _field(*spec) for name, spec in fields})


def same(a, b) -> bool:  # noqa: ANN001 - two rosbags messages or field values
    """Field-by-field equality, NaN equal to NaN, arrays of the same dtype."""
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return a == b or (np.isnan(a) and np.isnan(b))
    return a == b


@pytest.mark.parametrize("typename", sorted(schema_files()))
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_every_one_of_our_messages_survives_cdr_with_random_field_values(typename, data):
    msg = data.draw(messages(typename))
    back = deserialize(serialize(msg), typename)
    assert same(back, msg)
    assert serialize(back) == serialize(msg)


@settings(max_examples=100, deadline=None)
@given(ns=st.integers(0, 2**63 - 1))
def test_nanosecond_stamps_survive_builtin_time(ns):
    stamp = ns_to_stamp(ns)
    assert stamp_to_ns(stamp) == ns and 0 <= stamp.nanosec < 1_000_000_000


@st.composite
def images(draw, encodings=tuple(ENCODINGS)):  # noqa: ANN001 - hypothesis draw
    encoding = draw(st.sampled_from(encodings))
    dtype, channels = ENCODINGS[encoding]
    shape = (draw(st.integers(1, 9)), draw(st.integers(1, 9))) + ((channels,) if channels > 1 else ())
    pixels = draw(hnp.arrays(dtype, shape, elements=hnp.from_dtype(np.dtype(dtype), allow_nan=True)))
    return encoding, pixels


@settings(max_examples=150, deadline=None)
@given(image=images(), padding=st.integers(0, 7), big_endian=st.booleans())
def test_any_image_reads_back_its_pixels_through_cdr_whatever_its_step_and_byte_order(image, padding, big_endian):
    encoding, pixels = image
    msg = numpy_to_image(pixels, encoding, header(1, "cam"))
    rows = np.asarray(msg.data).reshape(pixels.shape[0], -1)
    if big_endian:
        rows = pixels.astype(pixels.dtype.newbyteorder(">")).reshape(pixels.shape[0], -1).view(np.uint8)
    msg.data = np.pad(rows, ((0, 0), (0, padding))).reshape(-1)
    msg.step, msg.is_bigendian = rows.shape[1] + padding, int(big_endian)
    back = image_to_numpy(deserialize(serialize(msg), "sensor_msgs/msg/Image"))
    assert back.dtype == pixels.dtype and np.array_equal(back, pixels, equal_nan=pixels.dtype.kind == "f")


@settings(max_examples=100, deadline=None)
@given(millimetres=hnp.arrays(np.uint16, st.tuples(st.integers(1, 8), st.integers(1, 8))))
def test_millimetre_depth_becomes_metres_and_zero_becomes_invalid(millimetres):
    metres = depth_to_metres(numpy_to_image(millimetres, "16UC1", header(0, "cam")))
    valid = millimetres > 0
    np.testing.assert_allclose(metres[valid], millimetres[valid] * 1e-3, rtol=1e-6)
    assert np.isnan(metres[~valid]).all()


@settings(max_examples=100, deadline=None)
@given(depth=hnp.arrays(np.float32, st.tuples(st.integers(1, 8), st.integers(1, 8)),
                        elements=st.one_of(st.floats(0.0625, 30.0, width=32),
                                           st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -1.0]))))
def test_metric_depth_survives_compressed_depth_within_one_quantisation_step(depth):
    back = image_to_numpy(decompress(compress_depth(numpy_to_image(depth, "32FC1", header(0, "cam")))))
    a = DEPTH_QUANTIZATION * (DEPTH_QUANTIZATION + 1.0)
    b = 1.0 - a / DEPTH_MAX_M
    nearest_m = a / (65535.0 - b)  # inverse depth saturates at the uint16 maximum (about 0.15 m)
    stored = np.isfinite(depth) & (depth > 0) & (depth < DEPTH_MAX_M)
    near, far = stored & (depth < nearest_m), stored & (depth >= nearest_m)
    # Inverse depth v = a / z + b is truncated to an integer: z comes back within one step of v.
    step = depth[far].astype(np.float64) ** 2 / a
    assert (np.abs(back[far] - depth[far]) <= step * 1.01 + 1e-5).all()
    np.testing.assert_allclose(back[near], nearest_m, rtol=1e-5)
    assert np.isnan(back[~stored]).all()


@settings(max_examples=60, deadline=None)
@given(depth=hnp.arrays(np.uint16, st.tuples(st.integers(1, 8), st.integers(1, 8))))
def test_millimetre_depth_survives_compressed_depth_exactly(depth):
    back = decompress(compress_depth(numpy_to_image(depth, "16UC1", header(0, "cam"))))
    assert back.encoding == "16UC1" and np.array_equal(image_to_numpy(back), depth)


@settings(max_examples=80, deadline=None)
@given(image=images(("bgra8", "rgba8", "bgr8", "rgb8", "mono8", "mono16")))
def test_png_colour_and_mono_images_round_trip_exactly_as_bgr(image):
    encoding, pixels = image
    back = image_to_numpy(decompress(compress_colour(numpy_to_image(pixels, encoding, header(0, "cam")), "png")))
    expected = {"bgra8": lambda p: p[..., :3], "rgba8": lambda p: p[..., 2::-1], "rgb8": lambda p: p[..., ::-1]}
    assert np.array_equal(back, expected.get(encoding, lambda p: p)(pixels))


@settings(max_examples=60, deadline=None)
@given(colour=st.tuples(*[st.integers(0, 255)] * 3), size=st.tuples(st.integers(8, 40), st.integers(8, 40)))
def test_jpeg_keeps_a_flat_colour_within_a_few_levels(colour, size):
    pixels = np.broadcast_to(np.array(colour, np.uint8), (*size, 3)).copy()
    back = image_to_numpy(decompress(compress_colour(numpy_to_image(pixels, "bgr8", header(0, "cam")), "jpeg")))
    assert np.abs(back.astype(int) - pixels).max() <= 4


@settings(max_examples=100, deadline=None)
@given(position=st.tuples(*[st.floats(-1e3, 1e3)] * 3),
       quaternion=st.tuples(*[st.floats(-1.0, 1.0)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1))
def test_poses_survive_the_pose_message_in_x_y_z_w_order(position, quaternion):
    q = np.asarray(quaternion) / np.linalg.norm(quaternion)
    T = pose_to_matrix(position, tuple(q))
    back = pose_msg_to_matrix(deserialize(serialize(matrix_to_pose_msg(T), "geometry_msgs/msg/Pose"), "geometry_msgs/msg/Pose"))
    np.testing.assert_allclose(back, T, atol=1e-9)
    assert min(np.abs(matrix_to_quat(back[:3, :3]) - q).max(), np.abs(matrix_to_quat(back[:3, :3]) + q).max()) < 1e-9
