"""A rerun recording of a short in-process run holds every entity and the viewer layout, read back
with rerun's own reader, in a file or at a viewer the recording connects to."""

import socket
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from localnav_ros import cli
from localnav_ros.commands import run as run_command
from localnav_ros.msgs import header, make, matrix_to_pose_msg, numpy_to_image
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.scene_graph.spark_io import to_dsg_bytes
from localnav_ros.scene_graph.types import Frontier, ObjectNode, PlaceNode, RoomNode, SceneGraph
from localnav_ros.viz import RecorderTopics, VizError, attach_rerun, viewer_url

S = 1_000_000_000
BAG = Path(__file__).resolve().parents[2] / "bags" / "quadruped_person_chair"


def graph() -> SceneGraph:
    g = SceneGraph(stamp_ns=S)
    g.places = {0: PlaceNode(0, (0.0, 0.0, 0.0), room_id=3), 1: PlaceNode(1, (1.0, 0.0, 0.0), room_id=3)}
    g.rooms = {3: RoomNode(3, (0.5, 0.0, 0.0), "kitchen", (0, 1))}
    g.objects = {12: ObjectNode(12, "chair", (1.0, 0.5, 0.4), (0.8, 0.3, 0.0), (1.2, 0.7, 0.9), room_id=3)}
    g.frontiers = {7: Frontier(7, (2.0, 0.0, 0.0), 60)}
    return g


def odometry(stamp_ns: int, x: float):
    T = np.eye(4)
    T[0, 3] = x
    return make("nav_msgs/msg/Odometry", header=header(stamp_ns, "odom"), child_frame_id="zed_camera_link",
                pose=make("geometry_msgs/msg/PoseWithCovariance", pose=matrix_to_pose_msg(T)))


def messages() -> list[tuple[str, object, int]]:
    """One or more synthetic messages of every kind the recorder shows, with their stamps."""
    rgb = numpy_to_image(np.full((36, 64, 4), 128, np.uint8), "bgra8", header(S, "cam"))
    depth = numpy_to_image(np.full((36, 64), 2.0, np.float32), "32FC1", header(S, "cam"))
    labels = numpy_to_image(np.full((36, 64), 3, np.uint16), "mono16", header(S, "cam"))
    dsg = make("hydra_msgs/msg/DsgUpdate", header=header(2 * S, "odom"), full_update=True, sequence_number=1,
               layer_contents=np.frombuffer(to_dsg_bytes(graph()), np.uint8))
    prompt = make("localnav_msgs/msg/Prompt", header=header(3 * S, "odom"), request_id="r1", text="Find a chair.",
                  image=numpy_to_image(np.zeros((36, 64, 3), np.uint8), "rgb8", header(3 * S, "cam")))
    decision = make("localnav_msgs/msg/Decision", header=header(4 * S, "odom"), request_id="r1",
                    raw_text="navigate(12)", action="navigate", argument="12", valid=True, backend="teacher")
    pose = matrix_to_pose_msg(np.eye(4))
    goal = make("geometry_msgs/msg/PoseStamped", header=header(4 * S, "odom"), pose=pose)
    command = make("localnav_msgs/msg/PoseCommand", header=header(4 * S, "odom"), command=1, target=pose,
                   text="walk to the chair")
    twist = make("geometry_msgs/msg/TwistStamped", header=header(5 * S, "base_link"),
                 twist=make("geometry_msgs/msg/Twist", linear=make("geometry_msgs/msg/Vector3", x=0.5)))
    topics = RecorderTopics()
    return [(topics.rgb, rgb, S), (topics.depth, depth, S), (topics.semantics, labels, S),
            (topics.odom, odometry(S, 0.0), S), (topics.odom, odometry(2 * S, 0.01), 2 * S),
            (topics.odom, odometry(3 * S, 1.0), 3 * S), (topics.dsg, dsg, 2 * S), (topics.prompt, prompt, 3 * S),
            (topics.decision, decision, 4 * S), (topics.point_goal, goal, 4 * S),
            (topics.pose_command, command, 4 * S), (topics.cmd_vel, twist, 5 * S)]


EXPECTED_PATHS = {
    "/camera/rgb", "/camera/depth", "/camera/semantics", "/world", "/world/trajectory", "/world/agent",
    "/world/scene_graph/rooms", "/world/scene_graph/objects", "/world/scene_graph/frontiers",
    "/world/scene_graph/places", "/text/prompt", "/prompt/image", "/text/decisions", "/text/response",
    "/world/point_goal", "/world/pose_command", "/text/pose_commands",
    "/commands/cmd_vel/vx_mps", "/commands/cmd_vel/vy_mps", "/commands/cmd_vel/wz_radps",
}


def record(path, **options) -> object:
    runtime = InProcessRuntime()
    recorder = attach_rerun(runtime, path, **options)
    for topic, msg, stamp_ns in messages():
        runtime.publish(topic, msg, stamp_ns)
    runtime.spin_until(6 * S)
    recorder.close()
    return recorder


def test_a_short_run_records_every_entity_on_the_message_timeline(tmp_path):
    recorder = record(tmp_path / "run.rrd")
    store = RrdReader(tmp_path / "run.rrd").stream().collect()

    paths = set(store.schema().entity_paths())
    assert EXPECTED_PATHS <= paths
    assert recorder.counts["odom"] == 3 and not recorder.errors
    batches = {chunk.entity_path: chunk.to_record_batch() for chunk in store.stream().to_chunks()}
    stamps = batches["/text/decisions"].column("ros_time").to_pylist()
    assert [int(np.datetime64(t, "ns").astype(np.int64)) for t in stamps] == [4 * S]


def test_scene_graph_labels_carry_the_ids_the_decider_sees(tmp_path):
    record(tmp_path / "run.rrd")
    store = RrdReader(tmp_path / "run.rrd").stream().collect()
    chunks = {c.entity_path: c.to_record_batch() for c in store.stream().to_chunks()}
    labels = {path: chunks[path].column(f"{kind}:labels").to_pylist()[0]
              for path, kind in (("/world/scene_graph/rooms", "Points3D"), ("/world/scene_graph/objects", "Boxes3D"),
                                 ("/world/scene_graph/frontiers", "Points3D"))}
    assert labels == {"/world/scene_graph/rooms": ["R3 kitchen"], "/world/scene_graph/objects": ["O12 chair"],
                      "/world/scene_graph/frontiers": ["f7"]}


def test_odometry_closer_than_five_centimetres_does_not_grow_the_trajectory(tmp_path):
    record(tmp_path / "run.rrd")
    store = RrdReader(tmp_path / "run.rrd").stream().collect()
    rows = sum(c.num_rows for c in store.stream().to_chunks() if c.entity_path == "/world/trajectory")
    assert rows == 2


def test_a_scene_graph_that_does_not_decode_is_counted_not_raised(tmp_path):
    runtime = InProcessRuntime()
    recorder = attach_rerun(runtime, tmp_path / "bad.rrd", topics={"rgb": "", "depth": ""})
    bad = make("hydra_msgs/msg/DsgUpdate", header=header(S, "odom"), layer_contents=np.arange(7, dtype=np.uint8))
    runtime.publish("/localnav/dsg", bad, S)
    runtime.spin_until(2 * S)
    recorder.close()
    assert recorder.errors == {"dsg": 1} and runtime.stats().errors == 0


def test_an_unknown_topic_kind_is_refused(tmp_path):
    with pytest.raises(VizError, match=r"unknown recorder topic kinds \['camera'\]"):
        attach_rerun(InProcessRuntime(), tmp_path / "x.rrd", topics={"camera": "/cam"})


def test_camera_frames_closer_than_the_image_period_are_skipped(tmp_path):
    runtime = InProcessRuntime()
    recorder = attach_rerun(runtime, tmp_path / "thin.rrd", min_image_period_s=0.5)
    for i in range(6):  # 10 Hz for 0.6 s: frames at 0.0 and 0.5 s are kept
        stamp_ns = S + i * S // 10
        runtime.publish("/zed/zed_node/depth/depth_registered",
                        numpy_to_image(np.ones((4, 4), np.float32), "32FC1", header(stamp_ns, "cam")), stamp_ns)
    runtime.spin_until(3 * S)
    recorder.close()
    assert recorder.counts["depth"] == 2 and recorder.skipped["depth"] == 4


LAYOUT = {
    ("2D", "camera", "camera"), ("2D", "depth", "camera/depth"), ("2D", "set-of-marks", "prompt/image"),
    ("2D", "panorama", "prompt/panorama"), ("3D", "scene graph", "world"), ("TextDocument", "prompt", "text/prompt"),
    ("TextDocument", "response", "text/response"), ("TextLog", "decisions", "text"),
    ("TimeSeries", "cmd_vel", "commands/cmd_vel"),
}
"""(view class, name, origin) of every view the blueprint lays out."""


def views(path) -> set[tuple[str, str, str]]:
    """The views of the .rrd file's blueprint, read back with rerun's reader."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    found = set()
    for chunk in reader.stream(store=store).to_chunks():
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            columns = ("class_identifier", "display_name", "space_origin")
            found.add(tuple(batch.column(f"ViewBlueprint:{c}").to_pylist()[-1][0] for c in columns))
    return found


def test_the_recording_carries_the_viewer_layout(tmp_path):
    record(tmp_path / "run.rrd")
    assert views(tmp_path / "run.rrd") == LAYOUT


class FakeGrpcSink:
    """Stands in for rr.GrpcSink: keeps the URL and writes what the viewer would get to a file."""

    urls: list[str] = []
    folder: Path

    def __new__(cls, url=None):
        cls.urls.append(url)
        return rr.FileSink(str(cls.folder / "viewer.rrd"))


@pytest.fixture
def viewer(tmp_path, monkeypatch):
    FakeGrpcSink.urls, FakeGrpcSink.folder = [], tmp_path
    monkeypatch.setattr(rr, "GrpcSink", FakeGrpcSink)
    return FakeGrpcSink


def test_a_connect_address_streams_the_recording_and_its_layout_to_that_viewer(tmp_path, viewer):
    runtime = InProcessRuntime()
    recorder = attach_rerun(runtime, None, connect="192.168.1.20")
    for topic, msg, stamp_ns in messages():
        runtime.publish(topic, msg, stamp_ns)
    runtime.spin_until(6 * S)
    recorder.close()
    assert viewer.urls == ["rerun+http://192.168.1.20:9876/proxy"]
    assert EXPECTED_PATHS <= set(RrdReader(tmp_path / "viewer.rrd").stream().collect().schema().entity_paths())
    assert views(tmp_path / "viewer.rrd") == LAYOUT


@pytest.mark.parametrize("address, url", [
    ("laptop", "rerun+http://laptop:9876/proxy"), ("10.0.0.5:9877", "rerun+http://10.0.0.5:9877/proxy"),
    ("rerun+https://viewer.lab:443/proxy", "rerun+https://viewer.lab:443/proxy"),
])
def test_a_viewer_address_becomes_its_grpc_url(address, url):
    assert viewer_url(address) == url


@pytest.mark.parametrize("address", ["http://laptop:9876/proxy", "rerun+http://laptop:9876", "laptop:port", ":9876"])
def test_a_viewer_address_that_is_no_address_is_refused_with_the_forms_it_takes(address):
    with pytest.raises(VizError, match=r"neither HOST\[:PORT\] \(e.g. 192.168.1.20:9876\) nor a rerun\+http://"):
        viewer_url(address)


def test_localnav_replay_passes_rerun_connect_on_to_the_viewer(tmp_path, viewer, capsys):
    code = cli.main(["replay", str(BAG), "--decider", "replay", "--out", str(tmp_path / "out"),
                     "--rerun-connect", "127.0.0.1:9877"])
    assert code == 0, capsys.readouterr().err
    assert viewer.urls == ["rerun+http://127.0.0.1:9877/proxy"]
    assert "/world/scene_graph/objects" in RrdReader(tmp_path / "viewer.rrd").stream().collect().schema().entity_paths()


def test_localnav_run_passes_rerun_connect_on_to_the_harness(monkeypatch):
    passed = {}
    monkeypatch.setattr(run_command, "episode_tasks", lambda split, episodes, seed: [])
    monkeypatch.setattr(run_command, "run_tasks", lambda *args: passed.setdefault("args", args))
    monkeypatch.setattr(run_command, "summary_table", lambda content, out: "")
    args = cli.build_parser().parse_args(["run", "--rerun-connect", "laptop:9877"])
    assert args.run(args) == 0
    assert passed["args"][-2:] == (None, "rerun+http://laptop:9877/proxy")


@pytest.mark.slow
def test_a_viewer_that_cannot_be_reached_costs_a_warning_and_the_file_is_complete(tmp_path, caplog):
    with socket.socket() as probe:  # a port on this machine that nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    recorder = record(tmp_path / "run.rrd", connect=f"127.0.0.1:{port}")
    assert "missed the end of the recording" in caplog.text
    assert EXPECTED_PATHS <= set(RrdReader(tmp_path / "run.rrd").stream().collect().schema().entity_paths())
    assert recorder.counts["decision"] == 1
