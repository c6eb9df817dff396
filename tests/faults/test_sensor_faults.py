"""Sensor faults on the real quadruped bag, through the nodes `localnav replay` runs (teacher deciding).

Each test perturbs the recorded streams as a faulty camera, driver or VIO would, then checks that
no callback raised, that every depth frame that arrived is accounted for (integrated or counted
under a reason), and that the graph still holds what the task needs: the chair, the person on it,
the bag's three rooms, and a decider (the scripted teacher) that ends the task or drives to a chair.
"""

from __future__ import annotations

import numpy as np
import pytest

from localnav_ros.geometry import pose_to_matrix
from localnav_ros.msgs import image_to_numpy, numpy_to_image, pose_msg_to_matrix, stamp_to_ns
from localnav_ros.msgs.compressed import decompress
from tests.faults.bag_streams import (
    CAMERA_INFO,
    DEPTH,
    DEPTH_COMPRESSED,
    GOAL_LABELS,
    ODOM,
    RGB,
    RGB_COMPRESSED,
    SEMANTICS,
    SEMANTICS_COMPRESSED,
    TF,
    TF_STATIC,
    GraphRun,
    Item,
    bag_items,
    drop,
    map_depth,
    restamp,
    run_graph,
    retimed,
    shift_pose,
    stamp_of,
    with_raw_depth,
)

pytestmark = pytest.mark.slow  # each test replays the 67 s bag through five nodes (3-6 s of CPU)

SENSOR_TOPICS = {DEPTH_COMPRESSED, RGB_COMPRESSED, SEMANTICS_COMPRESSED, CAMERA_INFO, ODOM, TF}
FRAMES = 112  # depth frames in the bag, one every 0.6 s
ROOMS = 3  # rooms the builder maps from the clean bag


def run_faulty(items: list[Item]) -> GraphRun:
    return run_graph(items, taps=("/localnav/decision", "/localnav/point_goal"))


@pytest.fixture(scope="module")
def clean() -> GraphRun:
    """The unperturbed bag through the same graph: the reference the faults are held against."""
    return run_faulty(bag_items())


def depth_frames_in(items: list[Item]) -> int:
    return sum(1 for i in items if i.topic in (DEPTH, DEPTH_COMPRESSED))


def accounted_depth_frames(run: GraphRun) -> int:
    """Depth frames the builder integrated, dropped under a counted reason, or still holds."""
    node = run.builder
    lost = ("no_pose", "no_camera_info", "no_extrinsic")
    return (sum(node.builder.frame_counts.values()) + sum(node.frames.drops[r] for r in lost)
            + node.rejected["bad_depth"] + node.frames.pending)


def assert_heading_for_the_goal(run: GraphRun) -> None:
    """Every answer was valid, and the task ended with done() or is driving to a chair.

    A fault may change the graph enough for the teacher to walk up to the chair rather than
    call the goal reached from where the recording stops; both go for the goal.
    """
    decisions = run.taps["/localnav/decision"]
    assert decisions and all(d.valid for d in decisions)
    if decisions[-1].action == "done":
        (task,) = run.tasks()
        assert task.succeeded
        return
    assert decisions[-1].action == "navigate"
    goal = run.taps["/localnav/point_goal"][-1].pose.position
    chairs = [o.position_m for o in run.graph().objects.values() if o.label == "chair"]
    assert min(np.hypot(x - goal.x, y - goal.y) for x, y, _ in chairs) < 1.5


def assert_graph_survived(run: GraphRun, items: list[Item], rooms: int = ROOMS, heading: bool = True) -> None:
    """No callback raised, every depth frame is accounted for, the goal and `rooms` rooms are mapped,
    and (heading) the decider goes for the goal."""
    assert run.callback_errors() == {}
    assert run.result.stopped_early == "" and run.result.published == len(items)
    assert accounted_depth_frames(run) == depth_frames_in(items)
    assert GOAL_LABELS <= run.labels() and len(run.graph().rooms) == rooms
    if heading:
        assert_heading_for_the_goal(run)


def in_box_of(positions: np.ndarray, reference: np.ndarray, margin_m: float = 0.5) -> bool:
    """Every position lies in the bounding box of the reference positions, grown by margin_m."""
    low, high = reference.min(axis=0) - margin_m, reference.max(axis=0) + margin_m
    return bool(((positions >= low) & (positions <= high)).all())


def test_the_clean_bag_goes_for_the_chair_with_a_person_and_integrates_every_frame(clean):
    assert_graph_survived(clean, bag_items())
    assert clean.builder.builder.frame_counts == {"integrated": FRAMES}


def test_nan_and_inf_patches_in_every_depth_frame_leave_the_graph_intact(clean):
    rng = np.random.default_rng(0)

    def patches(_: int, depth: np.ndarray) -> np.ndarray:
        # ZED conventions: +inf beyond the depth range (here 4 m), NaN occluded, -inf too close.
        # (+inf over a wall would mean "free to max range" and rightly carve through it.)
        depth[depth > 4.0] = np.inf
        for value in (np.nan, -np.inf):
            for _ in range(4):
                row, col = rng.integers(0, depth.shape[0] - 60), rng.integers(0, depth.shape[1] - 80)
                depth[row:row + 60, col:col + 80] = value
        return depth

    items = map_depth(bag_items(), patches)
    run = run_faulty(items)
    assert_graph_survived(run, items)
    assert run.builder.builder.frame_counts == {"integrated": FRAMES}
    positions = np.array([o.position_m for o in run.graph().objects.values()])
    assert np.isfinite(positions).all()
    assert run.labels() == clean.labels()


def test_depth_frames_without_a_valid_pixel_are_counted_and_the_others_integrated():
    def invalid(index: int, depth: np.ndarray) -> np.ndarray | None:
        if index % 4 == 1:
            return np.full_like(depth, np.nan)
        if index % 4 == 3:
            return np.full_like(depth, -np.inf)  # everything too close
        return None

    items = map_depth(bag_items(), invalid)
    run = run_faulty(items)
    assert_graph_survived(run, items)
    assert run.builder.builder.frame_counts == {"integrated": FRAMES // 2, "no_valid_depth": FRAMES // 2}


def on_topic(items: list[Item], topic: str) -> list[Item]:
    return [i for i in items if i.topic == topic]


def test_millimetre_depth_where_metres_are_expected_is_converted_and_integrated(clean):
    items = with_raw_depth(bag_items())
    for item in on_topic(items, DEPTH)[1::2]:  # every other frame as an openni-mode driver sends it
        metres = image_to_numpy(item.msg)
        mm = np.where(np.isfinite(metres), np.clip(metres * 1000.0, 0, 65535), 0).astype(np.uint16)
        item.msg = numpy_to_image(mm, "16UC1", item.msg.header)
    run = run_faulty(items)
    assert_graph_survived(run, items)
    assert run.builder.builder.frame_counts == {"integrated": FRAMES}
    assert run.labels() == clean.labels()


def test_images_in_the_wrong_encoding_are_rejected_and_counted_on_every_topic():
    """Colour on the depth topic, colour and float label images, YUV colour images."""
    items = with_raw_depth(bag_items())
    colour = {stamp_of(i): i.msg for i in on_topic(items, RGB_COMPRESSED)}
    bad_depth = on_topic(items, DEPTH)[::5]
    for item in bad_depth:
        item.msg = decompress(colour[stamp_of(item)])
    labels = on_topic(items, SEMANTICS_COMPRESSED)
    bad_labels = labels[1::5] + labels[2::5]
    for item in bad_labels:
        ids = image_to_numpy(decompress(item.msg))
        item.topic = SEMANTICS
        item.msg = (numpy_to_image(np.dstack([ids.astype(np.uint8)] * 3), "rgb8", item.msg.header)
                    if item in labels[1::5] else numpy_to_image(ids.astype(np.float32), "32FC1", item.msg.header))
    bad_rgb = on_topic(items, RGB_COMPRESSED)[3::5]
    for item in bad_rgb:
        item.topic, item.msg = RGB, decompress(item.msg)
        item.msg.encoding = "yuv422"
    run = run_faulty(items)
    assert_graph_survived(run, items)
    builder, composer = run.builder, run.nodes["prompt_composer"]
    assert builder.rejected == {"bad_depth": len(bad_depth), "bad_labels": len(bad_labels)}
    # A depth frame whose labels were rejected is still integrated, unlabelled.
    assert builder.frames.drops["no_labels"] >= len(bad_labels) - len(bad_depth)
    assert composer.dropped["bad_depth"] == len(bad_depth) and composer.dropped["bad_rgb"] == len(bad_rgb)


def test_without_camera_info_every_depth_frame_is_counted_and_no_graph_is_published():
    items = [i for i in bag_items() if i.topic != CAMERA_INFO]
    run = run_faulty(items)
    assert run.callback_errors() == {} and run.updates == []
    assert run.builder.frames.drops == {"no_camera_info": FRAMES}
    assert run.nodes["prompt_composer"].dropped["rgb_before_camera_info"] == FRAMES
    assert run.tasks() == []  # the task waits for a graph; nothing is asked on no data


def test_camera_info_that_arrives_late_loses_only_the_frames_before_it():
    infos = [i for i in bag_items() if i.topic == CAMERA_INFO]
    first_ns = infos[20].log_time_ns
    items = [i for i in bag_items() if i.topic != CAMERA_INFO or i.log_time_ns >= first_ns]
    run = run_faulty(items)
    assert_graph_survived(run, items, rooms=ROOMS - 1)  # only the lost frames map the kitchen's room
    assert run.builder.frames.drops == {"no_camera_info": 20}
    assert run.builder.builder.frame_counts == {"integrated": FRAMES - 20}


def test_a_seeded_30_percent_drop_of_every_sensor_stream_is_counted_and_the_goal_still_found():
    items, dropped = drop(bag_items(), 0.3, SENSOR_TOPICS, seed=0)
    assert 0.25 < dropped / (FRAMES * len(SENSOR_TOPICS)) < 0.35
    run = run_faulty(items)
    assert_graph_survived(run, items)
    node = run.builder
    assert node.frames.drops["no_pose"] > 0 and node.frames.drops["no_labels"] > 0
    assert node.builder.frame_counts["integrated"] == depth_frames_in(items) - node.frames.drops["no_pose"]


def test_frames_arriving_out_of_order_are_dropped_as_such_and_counted():
    items = bag_items()
    frame_times = sorted({i.log_time_ns for i in items if i.topic == ODOM})
    swapped = {}
    for early, late in zip(frame_times[0::2], frame_times[1::2]):
        swapped[early], swapped[late] = late, early
    items = retimed(restamp(i, swapped[i.log_time_ns]) if i.topic in SENSOR_TOPICS and i.log_time_ns in swapped
                    else i for i in items)
    run = run_faulty(items)
    assert_graph_survived(run, items)
    # Of each swapped pair the newer frame comes first and is integrated; the older one is stale.
    assert run.builder.builder.frame_counts == {"integrated": FRAMES // 2, "out_of_order": FRAMES // 2}


def test_a_single_odometry_jump_is_dropped_without_smearing_the_map(clean):
    items = bag_items()
    jump_ns = [i for i in items if i.topic == ODOM][30].log_time_ns
    for item in items:
        if item.topic in (ODOM, TF) and item.log_time_ns == jump_ns:
            shift_pose(item, pose_to_matrix((8.0, 3.0, 0.0), (0.0, 0.0, 0.0, 1.0)))
    run = run_faulty(items)
    assert_graph_survived(run, items)
    assert run.builder.builder.frame_counts == {"integrated": FRAMES - 1, "pose_jump": 1}
    assert run.nodes["navigator"].navigator.odometry_jumps == 2  # out and back, not counted as travel
    assert run.labels() == clean.labels()
    clean_positions = np.array([o.position_m for o in clean.graph().objects.values()])
    assert in_box_of(np.array([o.position_m for o in run.graph().objects.values()]), clean_positions)


VIO_RESET_FRAME = 38  # at 22.8 s, while the first navigate() goal is out and the robot stands still


@pytest.fixture(scope="module")
def vio_reset() -> tuple[GraphRun, list[Item], np.ndarray]:
    """The bag with odometry (and tf) restarting from identity at VIO_RESET_FRAME: run, items, T_new_old."""
    items = bag_items()
    reset = [i for i in items if i.topic == ODOM][VIO_RESET_FRAME]
    T_new_old = np.linalg.inv(pose_msg_to_matrix(reset.msg.pose.pose))
    for item in items:
        if item.topic in (ODOM, TF) and item.log_time_ns >= reset.log_time_ns:
            shift_pose(item, T_new_old)
    return run_faulty(items), items, T_new_old


def test_a_vio_reset_to_identity_resets_the_map_and_builds_it_again_in_the_new_frame(clean, vio_reset):
    run, items, T_new_old = vio_reset
    # The new map holds what is seen after the reset, where the clean map has it: the goal's room.
    assert_graph_survived(run, items, rooms=1, heading=False)
    clean_rooms = np.array([r.position_m for r in clean.graph().rooms.values()]) @ T_new_old[:3, :3].T + T_new_old[:3, 3]
    # Room centres move with the part of the map seen, so only the frame is checked.
    assert in_box_of(np.array([r.position_m for r in run.graph().rooms.values()]), clean_rooms)
    # jump_reset_frames = 3: two frames are held back as jumps, the third re-anchors the map.
    assert run.builder.builder.frame_counts == {"integrated": FRAMES - 3, "pose_jump": 2, "reset_after_jump": 1}
    assert any(len(u.deleted_nodes) for u in run.updates), "the old graph's nodes are reported deleted"
    old = np.array([o.position_m for o in clean.graph().objects.values()])
    moved = old @ T_new_old[:3, :3].T + T_new_old[:3, 3]
    assert in_box_of(np.array([o.position_m for o in run.graph().objects.values()]), moved)


def test_after_a_vio_reset_the_navigators_point_goal_moves_with_the_map(vio_reset):
    """The goal keeps its place relative to the robot (exact here, where the robot stands still over
    the frame the reset spans; while moving it is off by that motion)."""
    run, items, T_new_old = vio_reset
    reset_ns = [i for i in items if i.topic == ODOM][VIO_RESET_FRAME].log_time_ns
    goals = run.taps["/localnav/point_goal"]
    before = [g for g in goals if stamp_to_ns(g.header.stamp) < reset_ns][-1]
    after = next(g for g in goals if stamp_to_ns(g.header.stamp) > reset_ns)
    decided = [stamp_to_ns(d.header.stamp) for d in run.taps["/localnav/decision"]]
    window = (stamp_to_ns(before.header.stamp), stamp_to_ns(after.header.stamp))
    assert not any(window[0] < t <= window[1] for t in decided), "one navigate() step on both sides"
    p = before.pose.position
    expected = T_new_old @ np.array([p.x, p.y, p.z, 1.0])
    assert np.hypot(after.pose.position.x - expected[0], after.pose.position.y - expected[1]) < 0.1


def test_a_gap_in_odometry_and_tf_drops_the_frames_without_a_pose_and_counts_them():
    items = bag_items()
    start_ns = items[0].log_time_ns
    in_gap = {id(i) for i in items if i.topic in (ODOM, TF) and 10e9 <= i.log_time_ns - start_ns < 14e9}
    items = [i for i in items if id(i) not in in_gap]
    run = run_faulty(items)
    assert_graph_survived(run, items)
    gap_frames = len(in_gap) // 2  # one odometry and one tf message per frame
    assert run.builder.frames.drops == {"no_pose": gap_frames}
    assert run.builder.builder.frame_counts == {"integrated": FRAMES - gap_frames}


def test_a_static_transform_that_arrives_late_loses_only_the_frames_before_it():
    items = bag_items()
    (static,) = [i for i in items if i.topic == TF_STATIC]
    late_ns = [i for i in items if i.topic == ODOM][15].log_time_ns
    items = retimed([i for i in items if i is not static] + [restamp(static, late_ns)])
    run = run_faulty(items)
    assert run.callback_errors() == {}
    assert accounted_depth_frames(run) == FRAMES
    assert run.builder.frames.drops == {"no_extrinsic": 15}
    assert GOAL_LABELS <= run.labels() and len(run.graph().rooms) == ROOMS - 1  # as with late camera info
