import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader

from localnav_ros.bags import BagError, BagWriter, read_bag, summarize
from localnav_ros.msgs import TYPESTORE, header, image_to_numpy, make, numpy_to_image


def write_sample(path, frames=5):
    rng = np.random.default_rng(0)
    with BagWriter(path, chunk_size=64 * 1024) as writer:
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
    with AnyReader([tmp_path / "bag"], default_typestore=TYPESTORE) as reader:
        assert sum(1 for _ in reader.messages()) == 10
    decoded = [m.ros_msg for m in read_ros2_messages(str(tmp_path / "bag" / "bag_0.mcap"))]
    assert len(decoded) == 10
    assert decoded[-1].goal_id == "g4" and decoded[-1].distance_to_goal_m == 4.0


def test_chunks_are_zstd_compressed(tmp_path):
    from mcap.reader import make_reader

    write_sample(tmp_path / "bag")
    with (tmp_path / "bag" / "bag_0.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}


def test_the_same_messages_give_byte_identical_bags(tmp_path):
    write_sample(tmp_path / "first" / "bag")
    write_sample(tmp_path / "second" / "bag")
    for name in ("metadata.yaml", "bag_0.mcap"):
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
    write_sample(tmp_path / "bag", frames=200)
    data = (tmp_path / "bag" / "bag_0.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    seen = []
    with pytest.raises(BagError, match=r"stopped after \d+ readable messages at byte"):
        for message in read_bag(cut):
            seen.append(message)
    assert 0 < len(seen) < 400


def test_a_corrupted_chunk_stops_the_read_with_a_clear_error(tmp_path):
    write_sample(tmp_path / "bag", frames=200)
    data = bytearray((tmp_path / "bag" / "bag_0.mcap").read_bytes())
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
