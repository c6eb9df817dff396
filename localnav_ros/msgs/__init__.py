"""Message types: the Jazzy typestore plus msg_schemas/, one factory for every runtime."""

from localnav_ros.msgs.convert import (
    depth_to_metres,
    header,
    image_to_numpy,
    image_to_rgb,
    matrix_to_pose_msg,
    ns_to_stamp,
    numpy_to_image,
    pose_msg_to_matrix,
    stamp_to_ns,
)
from localnav_ros.msgs.errors import MsgError
from localnav_ros.msgs.factory import deserialize, make, msg_type, serialize, typename_of
from localnav_ros.msgs.typestore import build_typestore, rihs01, schema_files, typestore

__all__ = [
    "MsgError",
    "build_typestore",
    "depth_to_metres",
    "deserialize",
    "header",
    "image_to_numpy",
    "image_to_rgb",
    "make",
    "matrix_to_pose_msg",
    "msg_type",
    "ns_to_stamp",
    "numpy_to_image",
    "pose_msg_to_matrix",
    "rihs01",
    "schema_files",
    "serialize",
    "stamp_to_ns",
    "typename_of",
    "typestore",
]
