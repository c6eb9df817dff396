"""The builder node in-process: camera_info, tf_static, odometry, depth and labels in; DsgUpdate out."""

import logging

import numpy as np

from localnav_ros.geometry import R_BODY_OPTICAL, matrix_to_quat
from localnav_ros.msgs import header, make, numpy_to_image
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.scene_graph import from_dsg_bytes
from localnav_ros.vocab import load_labelspace
from nodes.scene_graph_builder import SceneGraphBuilderNode

S = 1_000_000_000
W, H = 64, 48


def camera_info(stamp_ns):
    return make("sensor_msgs/msg/CameraInfo", header=header(stamp_ns, "zed_left_camera_frame_optical"), width=W,
                height=H, k=np.array([50.0, 0, 32.0, 0, 50.0, 24.0, 0, 0, 1]))


def tf_static():
    def transform(parent, child, R, t):
        q = matrix_to_quat(R)
        return make("geometry_msgs/msg/TransformStamped", header=header(0, parent), child_frame_id=child,
                    transform=make("geometry_msgs/msg/Transform",
                                   translation=make("geometry_msgs/msg/Vector3", x=t[0], y=t[1], z=t[2]),
                                   rotation=make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3])))
    return make("tf2_msgs/msg/TFMessage", transforms=[
        transform("zed_camera_link", "zed_left_camera_frame", np.eye(3), (0.0, 0.06, 0.0)),
        transform("zed_left_camera_frame", "zed_left_camera_frame_optical", R_BODY_OPTICAL, (0.0, 0.0, 0.0)),
    ])


def odometry(stamp_ns, pitch_rad=0.0):
    """zed_camera_link 1 m above the odom origin, looking along x, pitched pitch_rad down."""
    c, s = np.cos(pitch_rad), np.sin(pitch_rad)
    q = matrix_to_quat(np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]))
    pose = make("geometry_msgs/msg/Pose", position=make("geometry_msgs/msg/Point", z=1.0),
                orientation=make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]))
    return make("nav_msgs/msg/Odometry", header=header(stamp_ns, "odom"), child_frame_id="zed_camera_link",
                pose=make("geometry_msgs/msg/PoseWithCovariance", pose=pose))


def images(stamp_ns):
    depth = np.full((H, W), 2.0, dtype=np.float32)
    labels = np.full((H, W), 1, dtype=np.uint16)
    labels[10:40, 20:44] = 3
    depth[10:40, 20:44] = 1.5
    return (numpy_to_image(depth, "32FC1", header(stamp_ns, "zed_left_camera_frame_optical")),
            numpy_to_image(labels, "mono16", header(stamp_ns, "zed_left_camera_frame_optical")))


def map_to_odom(stamp_ns, x, y, yaw_rad):
    """/tf with map -> odom (odom -> zed_camera_link beside it, as the ZED wrapper sends both)."""
    def transform(parent, child, t, yaw):
        q = matrix_to_quat(np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0, 0, 1.0]]))
        return make("geometry_msgs/msg/TransformStamped", header=header(stamp_ns, parent), child_frame_id=child,
                    transform=make("geometry_msgs/msg/Transform",
                                   translation=make("geometry_msgs/msg/Vector3", x=t[0], y=t[1], z=t[2]),
                                   rotation=make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3])))
    return make("tf2_msgs/msg/TFMessage", transforms=[transform("odom", "zed_camera_link", (0.0, 0.0, 1.0), 0.0),
                                                     transform("map", "odom", (x, y, 0.0), yaw_rad)])


def run(with_camera_info=True, tf=None, runtime=None, **overrides):
    runtime = runtime or InProcessRuntime()
    node = SceneGraphBuilderNode(runtime, rate_hz=2.0, **overrides)
    updates = []
    runtime.subscribe("/localnav/dsg", updates.append)
    runtime.publish("/tf_static", tf_static(), 0)
    for stamp, message in tf or ():
        runtime.publish("/tf", message, stamp)
    for k in range(1, 9):
        stamp = k * S // 10
        if with_camera_info:
            runtime.publish("/zed/zed_node/rgb/color/rect/camera_info", camera_info(stamp), stamp)
        runtime.publish("/zed/zed_node/odom", odometry(stamp), stamp)
        depth, labels = images(stamp)
        runtime.publish("/zed/zed_node/depth/depth_registered", depth, stamp)
        runtime.publish("/localnav/semantics", labels, stamp)
    runtime.spin_until(2 * S)
    return node, updates


def test_node_publishes_a_dsg_update_with_the_chair_it_saw():
    node, updates = run()
    assert node.builder.frame_counts["integrated"] == 8
    assert [u.sequence_number for u in updates] == list(range(1, len(updates) + 1)) and updates[0].full_update
    graph = from_dsg_bytes(bytes(np.asarray(updates[-1].layer_contents, dtype=np.uint8)), load_labelspace())
    chairs = [o for o in graph.objects.values() if o.label == "chair"]
    assert len(chairs) == 1
    assert abs(chairs[0].position_m[0] - 1.5) < 0.15 and abs(chairs[0].position_m[2] - 1.0) < 0.2
    assert len(node.path) == 1  # the camera stood still: one point of path, not one a graph update


def test_markers_are_built_only_while_their_topic_has_a_subscriber():
    quiet = InProcessRuntime()
    _, updates = run(runtime=quiet)
    assert updates and quiet.stats().published.get("/localnav/scene_graph/markers", 0) == 0
    watched, markers = InProcessRuntime(), []
    watched.subscribe("/localnav/scene_graph/markers", markers.append)
    _, updates = run(runtime=watched)
    assert len(markers) == len(updates) and any(m.ns == "objects" for m in markers[-1].markers)


def test_node_without_camera_info_waits_and_warns_once(caplog):
    with caplog.at_level(logging.WARNING):
        node, updates = run(with_camera_info=False)
    assert node.builder.map.frames_integrated == 0 and updates == []
    assert node.frames.drops["no_camera_info"] == 8
    assert sum("no camera_info yet" in r.getMessage() for r in caplog.records) == 1


def test_node_warns_once_when_the_odometry_frame_is_not_level(caplog):
    """A level camera 1 m above a floor, reported by odometry as pitched 0.1 rad down: the floor leans
    5.7 degrees in odom, and the node says which ZED setting levels it; reported level, it is quiet."""
    floor = load_labelspace().index("floor")
    rows = np.arange(H)[:, None] + 0.5 - 24.0
    depth = np.where(rows > 0, 1.0 * 50.0 / np.maximum(rows, 1e-6), np.inf).repeat(W, axis=1).astype(np.float32)
    labels = np.where(rows > 0, floor, 0).repeat(W, axis=1).astype(np.uint16)

    def warnings(pitch_rad):
        runtime = InProcessRuntime()
        SceneGraphBuilderNode(runtime, rate_hz=2.0)
        runtime.publish("/tf_static", tf_static(), 0)
        for k in range(1, 9):
            stamp = k * S // 10
            runtime.publish("/zed/zed_node/rgb/color/rect/camera_info", camera_info(stamp), stamp)
            runtime.publish("/zed/zed_node/odom", odometry(stamp, pitch_rad), stamp)
            optical = header(stamp, "zed_left_camera_frame_optical")
            runtime.publish("/zed/zed_node/depth/depth_registered", numpy_to_image(depth, "32FC1", optical), stamp)
            runtime.publish("/localnav/semantics", numpy_to_image(labels, "mono16", optical), stamp)
        caplog.clear()
        with caplog.at_level(logging.WARNING):
            runtime.spin_until(3 * S)
        return [r.getMessage() for r in caplog.records if "tilted" in r.getMessage()]

    assert warnings(0.0) == []
    tilted = warnings(0.1)
    assert len(tilted) == 1 and "set_gravity_as_origin" in tilted[0] and "5." in tilted[0]


def chairs_of(update):
    graph = from_dsg_bytes(bytes(np.asarray(update.layer_contents, dtype=np.uint8)), load_labelspace())
    return [o for o in graph.objects.values() if o.label == "chair"]


def test_with_map_frame_map_the_graph_is_built_in_map_through_map_to_odom():
    """odom sits 10 m along map x, turned 90 degrees: the chair 1.5 m ahead in odom is at map (10, 1.5).
    Frames older than the first map -> odom (0.35 s) are dropped, the rest integrated."""
    node, updates = run(tf=[(S * 35 // 100, map_to_odom(S * 35 // 100, 10.0, 0.0, np.pi / 2))], map_frame="map")
    assert node.frames.drops["no_map_odom"] == 3 and node.builder.frame_counts["integrated"] == 5
    assert updates and all(u.header.frame_id == "map" for u in updates)
    (chair,) = chairs_of(updates[-1])
    assert abs(chair.position_m[0] - 10.0) < 0.15 and abs(chair.position_m[1] - 1.5) < 0.15


def test_by_default_the_graph_stays_in_odom_whatever_tf_says():
    node, updates = run(tf=[(0, map_to_odom(0, 10.0, 0.0, np.pi / 2))])
    assert node.builder.frame_counts["integrated"] == 8 and updates[-1].header.frame_id == "odom"
    (chair,) = chairs_of(updates[-1])
    assert abs(chair.position_m[0] - 1.5) < 0.15 and abs(chair.position_m[1]) < 0.15
