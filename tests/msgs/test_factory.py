import numpy as np
import pytest

from localnav_ros.msgs import (
    MsgError,
    deserialize,
    make,
    msg_type,
    rihs01,
    schema_files,
    serialize,
    typestore,
)


def test_every_schema_file_is_registered_in_the_typestore():
    names = set(schema_files())
    assert {"localnav_msgs/msg/Prompt", "hydra_msgs/msg/DsgUpdate", "unitree_api/msg/Request"} <= names
    assert names <= set(typestore().fielddefs)


def test_make_fills_unspecified_fields_with_ros_defaults():
    msg = make("localnav_msgs/msg/Decision", action="navigate", argument="6")
    assert msg.action == "navigate" and msg.argument == "6"
    assert msg.raw_text == "" and msg.valid is False and msg.prompt_tokens == 0
    assert msg.prompt_seconds == 0.0 and isinstance(msg.prompt_seconds, float)
    assert msg.header.stamp.sec == 0 and msg.header.frame_id == ""


def test_make_gives_numpy_arrays_for_primitive_sequences_and_lists_for_the_rest():
    prompt = make("localnav_msgs/msg/Prompt")
    assert prompt.valid_object_ids.dtype == np.uint32 and prompt.valid_object_ids.size == 0
    assert prompt.image.data.dtype == np.uint8
    odom = make("nav_msgs/msg/Odometry")
    assert odom.pose.covariance.shape == (36,)
    assert make("tf2_msgs/msg/TFMessage").transforms == []


def test_make_rejects_unknown_types_and_fields():
    with pytest.raises(MsgError, match="unknown message type 'nope/msg/X'"):
        make("nope/msg/X")
    with pytest.raises(MsgError, match="has no field.*'colour'"):
        make("localnav_msgs/msg/Task", colour="red")


def test_constants_of_our_messages_are_class_attributes():
    status = msg_type("localnav_msgs/msg/PlannerStatus")
    assert (status.IDLE, status.MOVING, status.REACHED, status.BLOCKED, status.STALE) == (0, 1, 2, 3, 4)


def test_serialize_round_trips_every_one_of_our_types():
    for name in schema_files():
        msg = make(name)
        assert serialize(deserialize(serialize(msg), name)) == serialize(msg)


def test_deserialize_reports_bytes_that_do_not_fit_the_type():
    with pytest.raises(MsgError, match="do not decode as localnav_msgs/msg/Prompt"):
        deserialize(b"\x00\x01\x00\x00\x05", "localnav_msgs/msg/Prompt")


def test_rihs01_hash_of_a_standard_type_matches_jazzy():
    # The hash rosbag2 on Jazzy records for std_msgs/msg/String.
    assert rihs01("std_msgs/msg/String") == (
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    )
    assert rihs01("localnav_msgs/msg/Prompt").startswith("RIHS01_")
    with pytest.raises(MsgError, match="unknown message type"):
        rihs01("nope/msg/X")
