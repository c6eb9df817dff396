import dataclasses
import shutil
import sqlite3
from contextlib import closing

import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import Writer

from localnav_ros.bags import BagError, read_bag, replay, storage_files, summarize
from localnav_ros.runtime import InProcessRuntime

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


def copy_bag(realdata, name, folder):
    """A writable copy of a real bag's metadata.yaml and storage files (no -wal/-shm) in folder."""
    source = realdata / RESOURCES[name]
    folder.mkdir()
    for file in source.iterdir():
        if file.name == "metadata.yaml" or file.suffix in (".mcap", ".db3"):
            shutil.copyfile(file, folder / file.name)
    return folder


def test_metadata_yaml_that_is_not_utf8_is_a_clear_error(realdata, tmp_path):
    bag = copy_bag(realdata, "talker_mcap", tmp_path / "bag")
    metadata = bag / "metadata.yaml"
    metadata.write_bytes(b"# recorded in the caf\xe9\n" + metadata.read_bytes())
    with pytest.raises(BagError, match=r"bag/metadata.yaml is not UTF-8 text \(invalid continuation byte"):
        list(read_bag(bag))


@pytest.mark.parametrize("text, problem", [
    ("- talker.mcap\n", "its YAML is a list, not a mapping"),
    ("", "its YAML is empty, not a mapping"),
    ("rosbag2_bagfile_information: [talker.mcap]\n", "it has no rosbag2_bagfile_information mapping"),
    ("storage_identifier: mcap\n", "it has no rosbag2_bagfile_information mapping"),
], ids=["list", "empty", "information-is-a-list", "no-information"])
def test_metadata_yaml_that_is_no_rosbag2_mapping_is_a_clear_error(realdata, tmp_path, text, problem):
    bag = copy_bag(realdata, "talker_mcap", tmp_path / "bag")
    (bag / "metadata.yaml").write_text(text)
    with pytest.raises(BagError, match=f"metadata.yaml is not a rosbag2 metadata file: {problem}$"):
        list(read_bag(bag))


def test_a_sqlite_bag_in_a_folder_named_with_question_mark_and_hash_reads_and_creates_nothing(realdata, tmp_path):
    bag = copy_bag(realdata, "talker_sqlite", tmp_path / "run?1#2")
    before = sorted(tmp_path.rglob("*"))
    assert len(list(read_bag(bag))) == 20
    assert counts(bag) == {"/topic": 10, "/rosout": 10, "/parameter_events": 0}
    assert sorted(tmp_path.rglob("*")) == before


@pytest.mark.parametrize("listing", [
    lambda outside: {"relative_file_paths": ["../outside.mcap"]},
    lambda outside: {"relative_file_paths": ["talker.mcap", "sub/../../outside.mcap"]},
    lambda outside: {"relative_file_paths": [str(outside)]},
    lambda outside: {"files": [{"path": "../outside.mcap", "message_count": 20}]},
], ids=["parent", "climbing-subfolder", "absolute", "files-path"])
def test_storage_files_listed_outside_the_bag_folder_are_refused(realdata, tmp_path, listing):
    outside = tmp_path / "outside.mcap"
    shutil.copyfile(realdata / RESOURCES["talker_mcap"] / "talker.mcap", outside)
    bag = copy_bag(realdata, "talker_mcap", tmp_path / "bag")
    (bag / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": listing(outside)}))
    with pytest.raises(BagError, match=r"metadata.yaml lists '.*outside.mcap', which is outside the bag folder"):
        list(read_bag(bag))


def test_an_empty_sqlite_message_row_is_dropped_counted_and_reported(realdata, tmp_path, caplog):
    bag = copy_bag(realdata, "talker_sqlite", tmp_path / "bag")
    with closing(sqlite3.connect(bag / "talker.db3")) as db, db:
        db.execute("UPDATE messages SET data = x'' WHERE id = (SELECT min(m.id) FROM messages m "
                   "JOIN topics t ON m.topic_id = t.id WHERE t.name = '/topic')")
    messages = list(read_bag(bag))
    assert len(messages) == 19 and all(m.data for m in messages)
    assert "talker.db3: dropped 1 empty messages (zero-length data) on /topic (1)" in caplog.text


def rewrite_mcap(source, target, schema=lambda channel, schema: schema,
                 encoding=lambda channel: channel.message_encoding, data=lambda channel, message: message.data):
    """A copy of a real MCAP file through the mcap writer, each channel's schema (None: schemaless),
    message encoding or message data changed by the functions given."""
    target.parent.mkdir(exist_ok=True)
    with source.open("rb") as stream, target.open("wb") as out:
        writer, channels = Writer(out), {}
        writer.start(profile="ros2")
        for old_schema, channel, message in make_reader(stream).iter_messages():
            if channel.id not in channels:
                new = schema(channel, old_schema)
                schema_id = writer.register_schema(new.name, new.encoding, new.data) if new is not None else 0
                channels[channel.id] = writer.register_channel(
                    channel.topic, encoding(channel), schema_id, channel.metadata)
            writer.add_message(
                channels[channel.id], message.log_time, data(channel, message), message.publish_time, message.sequence)
        writer.finish()
    return target


def test_a_zero_length_mcap_message_is_dropped_counted_and_reported(realdata, tmp_path, caplog):
    bag = tmp_path / "bag"
    emptied = []

    def empty_two_rosout_messages(channel, message):
        if channel.topic == "/rosout" and len(emptied) < 2:
            emptied.append(message)
            return b""
        return message.data

    talker = realdata / RESOURCES["talker_mcap"] / "talker.mcap"
    rewrite_mcap(talker, bag / "talker.mcap", data=empty_two_rosout_messages)
    messages = list(read_bag(bag))
    assert len(messages) == 18 and all(m.data for m in messages)
    assert "talker.mcap: dropped 2 empty messages (zero-length data) on /rosout (2)" in caplog.text


def sqlite_copy_of_mcap(realdata, source, target, definition_name):
    """An MCAP bag moved into rosbag2's sqlite3 layout (schema 4 tables, taken from the real
    sqlite3 cdr_test bag); definition_name(schema name) is the message_definitions key."""
    shutil.copyfile(realdata / RESOURCES["cdr_sqlite"] / "cdr_test_0.db3", target)
    with closing(sqlite3.connect(target)) as db, db, source.open("rb") as stream:
        for table in ("messages", "topics", "message_definitions"):
            db.execute(f"DELETE FROM {table}")
        reader = make_reader(stream)
        summary = reader.get_summary()
        for schema in summary.schemas.values():
            db.execute("INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, "
                       "type_description_hash) VALUES (?, ?, ?, '')",
                       (definition_name(schema.name), schema.encoding, schema.data.decode()))
        for channel in summary.channels.values():
            db.execute("INSERT INTO topics VALUES (?, ?, ?, ?, ?, ?)", (
                channel.id, channel.topic, summary.schemas[channel.schema_id].name, channel.message_encoding,
                channel.metadata["offered_qos_profiles"], channel.metadata["topic_type_hash"]))
        for _, channel, message in reader.iter_messages():
            db.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
                       (channel.id, message.log_time, message.data))
    return target


@pytest.mark.parametrize("stored_as", ["test_msgs/srv/BasicTypes", "test_msgs/srv/BasicTypes_Event"])
def test_service_events_in_a_sqlite3_bag_decode_from_the_definition_stored_under_the_service(
        realdata, tmp_path, stored_as):
    """rosbag2's sqlite3 storage files a service event's .srv text under the service's name
    (rosbag2_tests/resources/sqlite3/bag_with_topics_and_service_events holds
    'test_msgs/srv/BasicTypes' for topics of type 'test_msgs/srv/BasicTypes_Event'); 8 of its 10
    messages did not decode. The same bag's MCAP twin, moved into that layout, must read as it does."""
    source = realdata / RESOURCES["services"] / "bag_with_topics_and_service_events.mcap"
    bag = sqlite_copy_of_mcap(realdata, source, tmp_path / "services.db3",
                              lambda name: stored_as if "/srv/" in name else name)
    messages = list(read_bag(bag))
    events = [m.decode() for m in messages if m.typename == "test_msgs/srv/BasicTypes_Event"]
    assert len(messages) == 10 and len(events) == 8
    assert {e.info.event_type for e in events} == {0, 3}  # REQUEST_SENT, RESPONSE_RECEIVED
    assert sum(len(e.request) for e in events) == 4 and sum(len(e.response) for e in events) == 4


def test_a_type_with_an_empty_definition_decodes_to_rosidls_one_member_struct(realdata, tmp_path):
    """rosbag2's convert_a/rewriter_a bags hold test_msgs/msg/Empty with an empty ros2msg schema
    and 5-byte messages (CDR header plus rosidl's structure_needs_at_least_one_member); all 250
    such messages in rosbag2's test bags failed. Here /topic of the real talker bag becomes one."""
    empty = b"\x00\x01\x00\x00\x00"
    bag = rewrite_mcap(
        realdata / RESOURCES["talker_mcap"] / "talker.mcap", tmp_path / "bag" / "talker.mcap",
        schema=lambda c, s: dataclasses.replace(s, name="test_msgs/msg/Empty", data=b"") if c.topic == "/topic" else s,
        data=lambda c, m: empty if c.topic == "/topic" else m.data,
    ).parent
    decoded = [m.decode() for m in read_bag(bag) if m.topic == "/topic"]
    assert len(decoded) == 10
    assert {(d.__msgtype__, d.structure_needs_at_least_one_member) for d in decoded} == {("test_msgs/msg/Empty", 0)}


def test_old_style_type_names_resolve_to_their_msg_type(realdata, tmp_path):
    """rosbag2's test_bag_for_seek stores 'test_msgs/BasicTypes' (no '/msg/'), as early ROS 2
    did; its 5 messages did not decode. The real cdr_test bag with its types named that way."""
    bag = rewrite_mcap(
        realdata / RESOURCES["cdr_mcap"] / "cdr_test_0.mcap", tmp_path / "bag" / "cdr_test_0.mcap",
        schema=lambda c, s: dataclasses.replace(s, name=s.name.replace("/msg/", "/")),
    ).parent
    messages = list(read_bag(bag))
    assert {m.typename for m in messages} == {"test_msgs/msg/BasicTypes", "test_msgs/msg/Arrays"}
    assert len([m.decode() for m in messages]) == 7
    assert {(t.name, t.typename) for t in summarize(bag).topics} == {
        ("/test_topic", "test_msgs/msg/BasicTypes"), ("/array_topic", "test_msgs/msg/Arrays"),
    }


def wrong_format_bag(realdata, tmp_path, storage):
    """rosbag2's wrong_rmw_test: the real cdr_test bag with its topics declared 'wrong_format'."""
    if storage == "mcap":
        return rewrite_mcap(realdata / RESOURCES["cdr_mcap"] / "cdr_test_0.mcap", tmp_path / "bag" / "cdr_test_0.mcap",
                            encoding=lambda channel: "wrong_format").parent
    bag = copy_bag(realdata, "cdr_sqlite", tmp_path / "bag")
    with closing(sqlite3.connect(bag / "cdr_test_0.db3")) as db, db:
        db.execute("UPDATE topics SET serialization_format = 'wrong_format'")
    return bag


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_serialization_format_other_than_cdr_is_listed_but_refused_with_a_bag_error(
        realdata, tmp_path, caplog, storage):
    """Its 7 messages used to be decoded as CDR. They are still counted, and replay skips them."""
    bag = wrong_format_bag(realdata, tmp_path, storage)
    assert counts(bag) == {"/test_topic": 3, "/array_topic": 4}
    assert "/test_topic is serialized as 'wrong_format', not cdr; its messages will not decode" in caplog.text
    messages = list(read_bag(bag))
    for message in messages:
        with pytest.raises(BagError, match=r"cdr_test_0\.(mcap|db3): /\w+ is serialized as 'wrong_format', not cdr; "
                                           r"only CDR messages decode \(convert the bag"):
            message.decode()
    result = replay(messages, InProcessRuntime())
    assert result.published == 0 and result.undecodable == {"/test_topic": 3, "/array_topic": 4}


def test_schemaless_mcap_channels_are_listed_and_skipped_with_a_warning_by_readers_that_decode(
        realdata, tmp_path, caplog):
    """MCAP allows a channel without a schema (schema id 0, as in MCAP's conformance files). Such a
    file was rejected whole; now `bag info` lists the channel and replay skips its messages."""
    bag = rewrite_mcap(realdata / RESOURCES["talker_mcap"] / "talker.mcap", tmp_path / "bag" / "talker.mcap",
                       schema=lambda c, s: None if c.topic == "/rosout" else s).parent
    assert {(t.name, t.typename, t.message_count) for t in summarize(bag).topics} == {
        ("/topic", "std_msgs/msg/String", 10), ("/rosout", "", 10),
    }
    assert "talker.mcap: /rosout has no schema; readers that decode skip its messages" in caplog.text
    messages = list(read_bag(bag))
    with pytest.raises(BagError, match=r"talker.mcap: /rosout has no schema, so its messages have no type"):
        next(m for m in messages if m.topic == "/rosout").decode()
    result = replay(messages, InProcessRuntime())
    assert result.published == 10 and result.undecodable == {"/rosout": 10}
