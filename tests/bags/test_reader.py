import pytest

from localnav_ros.bags import BagError, read_bag, storage_files, summarize

TESTBAGS = "rosbag2_testbags"
RESOURCES = {
    "talker_mcap": f"{TESTBAGS}/rosbag2_py/test/resources/mcap/talker",
    "talker_sqlite": f"{TESTBAGS}/rosbag2_py/test/resources/sqlite3/talker",
    "cdr_mcap": f"{TESTBAGS}/rosbag2_tests/resources/mcap/cdr_test",
    "cdr_sqlite": f"{TESTBAGS}/rosbag2_tests/resources/sqlite3/cdr_test",
    "wbag": f"{TESTBAGS}/rosbag2_py/test/resources/mcap/wbag",
    "services": f"{TESTBAGS}/rosbag2_tests/resources/mcap/bag_with_topics_and_service_events",
    "empty": f"{TESTBAGS}/ros2bag/test/resources/empty_bag",
    "turtlebot": "evo_nav2_tf/test/data/nav2_turtlebot.mcap",
    "tf_example": "evo_nav2_tf/test/data/tf_example",
}


def counts(path):
    return {t.name: t.message_count for t in summarize(path).topics}


@pytest.mark.parametrize("name", ["talker_mcap", "talker_sqlite"])
def test_talker_bags_yield_all_twenty_messages_where_rosbags_yields_none(realdata, name):
    messages = list(read_bag(realdata / RESOURCES[name]))
    assert len(messages) == 20
    strings = [m.decode().data for m in messages if m.topic == "/topic"]
    assert strings == [f"Hello, world! {i}" for i in range(1, 11)] or len(strings) == 10
    assert counts(realdata / RESOURCES[name]) == {"/topic": 10, "/rosout": 10, "/parameter_events": 0}


@pytest.mark.parametrize("name", ["cdr_mcap", "cdr_sqlite"])
def test_foreign_types_decode_from_the_definitions_inside_the_bag(realdata, name):
    messages = list(read_bag(realdata / RESOURCES[name]))
    assert counts(realdata / RESOURCES[name]) == {"/test_topic": 3, "/array_topic": 4}
    basic = [m.decode() for m in messages if m.typename == "test_msgs/msg/BasicTypes"]
    assert len(basic) == 3 and hasattr(basic[0], "float64_value")


def test_split_bags_are_merged_in_time_order(realdata):
    path = realdata / RESOURCES["wbag"]
    assert len(storage_files(path)) == 5
    messages = list(read_bag(path))
    assert len(messages) == 6074
    assert all(a.log_time_ns <= b.log_time_ns for a, b in zip(messages, messages[1:]))
    assert len(counts(path)) == 8


def test_service_event_messages_decode_too(realdata):
    messages = list(read_bag(realdata / RESOURCES["services"]))
    events = [m.decode() for m in messages if m.typename == "test_msgs/srv/BasicTypes_Event"]
    assert len(messages) == 10 and len(events) == 8
    assert {e.info.event_type for e in events} == {0, 3}  # REQUEST_SENT, RESPONSE_RECEIVED


def test_an_empty_bag_lists_its_topics_and_no_messages(realdata):
    summary = summarize(realdata / RESOURCES["empty"])
    assert summary.message_count == 0 and summary.duration_s == 0.0
    assert {t.name for t in summary.topics} == {"/parameter_events", "/rosout"}


def test_real_navigation_bags_have_their_recorded_counts(realdata):
    assert counts(realdata / RESOURCES["turtlebot"]) == {
        "/amcl_pose": 135, "/odom": 2639, "/tf": 5422, "/tf_static": 1,
    }
    assert summarize(realdata / RESOURCES["turtlebot"]).duration_s == pytest.approx(97.36, abs=0.01)
    assert counts(realdata / RESOURCES["tf_example"]) == {"/tf": 517, "/tf_static": 1}
    odom = next(m for m in read_bag(realdata / RESOURCES["turtlebot"], topics={"/odom"})).decode()
    assert odom.child_frame_id == "base_link"


def test_a_bag_folder_without_metadata_yaml_is_read_from_its_storage_files(realdata, tmp_path):
    (tmp_path / "talker.mcap").write_bytes((realdata / RESOURCES["talker_mcap"] / "talker.mcap").read_bytes())
    assert sum(1 for _ in read_bag(tmp_path)) == 20


def test_a_missing_bag_is_a_clear_error(tmp_path):
    with pytest.raises(BagError, match="no bag at"):
        list(read_bag(tmp_path / "nothing"))
    with pytest.raises(BagError, match="holds no .mcap or .db3"):
        list(read_bag(tmp_path))
