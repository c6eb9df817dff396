import re

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader

from localnav_ros.bags import BagError, BagWriter, read_bag, summarize
from localnav_ros.msgs import header, image_to_numpy, make, numpy_to_image, typestore

REFERENCE_METADATA = "rosbag2_testbags/rosbag2_tests/resources/mcap/bag_with_topics_and_service_events/metadata.yaml"
"""metadata.yaml as rosbag2 itself writes it (version 8: every key Jazzy's reader reads)."""
JAZZY_RECORDING = "evo_nav2_tf/test/data/nav2_turtlebot.mcap"
"""A Jazzy rosbag2 recording: its channels hold version 9 QoS profiles and rosbag2's RIHS01 hashes."""


def write_sample(path, frames=5):
    rng = np.random.default_rng(0)
    with BagWriter(path) as writer:
        writer.add_topic("/never", "std_msgs/msg/String")
        for i in range(frames):
            pixels = np.full((36, 64), i, np.float32) + rng.random((36, 64), dtype=np.float32) * 1e-3
            depth = numpy_to_image(pixels, "32FC1", header(i * 100_000_000, "cam"))
            writer.write("/depth", "sensor_msgs/msg/Image", i * 100_000_000, depth)
            status = make("localnav_msgs/msg/PlannerStatus", goal_id=f"g{i}", state=1, distance_to_goal_m=float(i))
            writer.write("/localnav/planner_status", "localnav_msgs/msg/PlannerStatus", i * 100_000_000 + 1, status)


def test_written_bags_read_back_with_our_reader(tmp_path):
    write_sample(tmp_path / "bag")
    messages = list(read_bag(tmp_path / "bag"))
    assert [m.topic for m in messages[:2]] == ["/depth", "/localnav/planner_status"]
    np.testing.assert_allclose(image_to_numpy(messages[4].decode()), np.full((36, 64), 2, np.float32), atol=1e-3)
    summary = summarize(tmp_path / "bag")
    assert {t.name: t.message_count for t in summary.topics} == {
        "/depth": 5, "/localnav/planner_status": 5, "/never": 0,
    }


def test_written_bags_read_with_rosbags_and_with_the_independent_mcap_ros2_decoder(tmp_path):
    write_sample(tmp_path / "bag")
    with AnyReader([tmp_path / "bag"], default_typestore=typestore()) as reader:
        assert sum(1 for _ in reader.messages()) == 10
    decoded = [m.ros_msg for m in read_ros2_messages(str(tmp_path / "bag" / "bag.mcap"))]
    assert len(decoded) == 10
    assert decoded[-1].goal_id == "g4" and decoded[-1].distance_to_goal_m == 4.0


def test_chunks_are_zstd_compressed(tmp_path):
    write_sample(tmp_path / "bag")
    with (tmp_path / "bag" / "bag.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}


def test_the_same_messages_give_byte_identical_bags(tmp_path):
    write_sample(tmp_path / "first" / "bag")
    write_sample(tmp_path / "second" / "bag")
    for name in ("metadata.yaml", "bag.mcap"):
        assert (tmp_path / "first" / "bag" / name).read_bytes() == (tmp_path / "second" / "bag" / name).read_bytes()


def test_a_writer_refuses_to_overwrite_and_to_change_a_topic_type(tmp_path):
    write_sample(tmp_path / "bag")
    with pytest.raises(BagError, match="exists"):
        BagWriter(tmp_path / "bag")
    with BagWriter(tmp_path / "other") as writer:
        writer.write("/x", "std_msgs/msg/String", 0, make("std_msgs/msg/String"))
        with pytest.raises(BagError, match="already holds std_msgs/msg/String"):
            writer.write("/x", "std_msgs/msg/Int32", 1, make("std_msgs/msg/Int32"))


def test_a_truncated_bag_yields_what_is_readable_then_says_where_it_stopped(tmp_path):
    write_sample(tmp_path / "bag", frames=400)  # 4 chunks of 1 MiB
    data = (tmp_path / "bag" / "bag.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    seen = []
    with pytest.raises(BagError, match=r"stopped after \d+ readable messages at byte"):
        for message in read_bag(cut):
            seen.append(message)
    assert 0 < len(seen) < 800


def test_a_corrupted_chunk_stops_the_read_with_a_clear_error(tmp_path):
    """Zeroed bytes inside zstd data still decompress; the chunk CRCs the writer fills in (rosbags
    leaves them 0, 'not computed') are what catch them."""
    write_sample(tmp_path / "bag", frames=400)
    data = bytearray((tmp_path / "bag" / "bag.mcap").read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(BagError, match="stopped after"):
        list(read_bag(bad))


def test_a_path_ending_in_mcap_writes_one_file_without_metadata(tmp_path):
    with BagWriter(tmp_path / "out" / "outputs.mcap") as writer:
        writer.write("/x", "std_msgs/msg/String", 5, make("std_msgs/msg/String", data="hi"))
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["outputs.mcap"]
    assert [m.decode().data for m in read_bag(tmp_path / "out" / "outputs.mcap")] == ["hi"]


def jazzy_channels(realdata):
    """{topic: (QoS profiles, RIHS01 hash)} of the Jazzy recording's channels."""
    with (realdata / JAZZY_RECORDING).open("rb") as stream:
        channels = make_reader(stream).get_summary().channels.values()
    return {
        c.topic: (yaml.safe_load(c.metadata["offered_qos_profiles"]), c.metadata["topic_type_hash"]) for c in channels
    }


def write_odom_and_tf_static(path):
    with BagWriter(path) as writer:
        writer.write("/tf_static", "tf2_msgs/msg/TFMessage", 10, make("tf2_msgs/msg/TFMessage"))
        writer.write("/odom", "nav_msgs/msg/Odometry", 20, make("nav_msgs/msg/Odometry"))
        writer.write("/odom", "nav_msgs/msg/Odometry", 30, make("nav_msgs/msg/Odometry"))


def test_metadata_yaml_has_the_keys_rosbag2_writes_and_jazzys_version_9_qos_and_type_hashes(realdata, tmp_path):
    """Jazzy's rosbag2 (rosbag2_storage yaml.hpp) reads every key below; from version 9 on it
    takes offered_qos_profiles as a YAML sequence of profiles with named policies (qos.cpp), and a
    string there (what this writer wrote before) fails `ros2 bag info` and `ros2 bag play`. For the
    topics the Jazzy recording also holds, the profiles and hashes are the ones rosbag2 recorded."""
    write_odom_and_tf_static(tmp_path / "bag")
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    reference = yaml.safe_load((realdata / REFERENCE_METADATA).read_text())["rosbag2_bagfile_information"]
    assert set(info) == set(reference)
    assert (info["version"], info["storage_identifier"], info["message_count"]) == (9, "mcap", 3)
    assert info["relative_file_paths"] == [f["path"] for f in info["files"]] == ["bag.mcap"]
    assert (info["starting_time"], info["duration"]) == ({"nanoseconds_since_epoch": 10}, {"nanoseconds": 20})
    assert set(info["files"][0]) == set(reference["files"][0])
    reference_topic = reference["topics_with_message_count"][0]
    jazzy = jazzy_channels(realdata)
    for entry in info["topics_with_message_count"]:
        assert set(entry) == set(reference_topic)
        topic = entry["topic_metadata"]
        assert set(topic) == set(reference_topic["topic_metadata"])
        assert topic["serialization_format"] == "cdr"
        assert (topic["offered_qos_profiles"], topic["type_description_hash"]) == jazzy[topic["name"]]
    assert {e["topic_metadata"]["name"]: e["message_count"] for e in info["topics_with_message_count"]} == {
        "/tf_static": 1, "/odom": 2,
    }


def test_the_mcap_file_is_laid_out_as_rosbag2s_mcap_storage_writes_it(realdata, tmp_path):
    """Jazzy's MCAP storage reads the 'rosbag2' metadata record (it must parse as version 9) and
    each channel's QoS string; schemas are ros2msg texts with every dependent type appended."""
    write_odom_and_tf_static(tmp_path / "bag")
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with (tmp_path / "bag" / "bag.mcap").open("rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        records = [m.metadata for m in reader.iter_metadata() if m.name == "rosbag2"]
        summary = reader.get_summary()
    assert [yaml.safe_load(r["serialized_metadata"]) for r in records] == [info]
    jazzy = jazzy_channels(realdata)
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) == jazzy[channel.topic][0]
    with (realdata / JAZZY_RECORDING).open("rb") as stream:
        recorded = {s.name: s for s in make_reader(stream).get_summary().schemas.values()}
    for schema in summary.schemas.values():
        assert schema.encoding == recorded[schema.name].encoding == "ros2msg"
        ours, theirs = (set(re.findall(r"^MSG: (\S+)$", s.data.decode(), re.M))
                        for s in (schema, recorded[schema.name]))
        assert ours == theirs != set()


def test_a_topic_of_an_unknown_type_is_refused_naming_the_remedy(tmp_path):
    with BagWriter(tmp_path / "bag") as writer:
        with pytest.raises(BagError, match=r"unknown message type 'foo_msgs/msg/Bar'; add its .msg file under"):
            writer.write_raw("/x", "foo_msgs/msg/Bar", 0, b"\x00\x01\x00\x00")
