"""ZED wrapper output: topics, encodings, frames, camera_info, odometry and tf, round-tripped through serialisation."""

import numpy as np
import pytest

from localnav_ros.geometry import invert, pose_to_matrix
from localnav_ros.msgs import deserialize, depth_to_metres, image_to_numpy, image_to_rgb, pose_msg_to_matrix, serialize
from localnav_ros.sim import ZED2I_640X360, Renderer
from localnav_ros.sim.agents import BodyPose, camera_pose
from localnav_ros.sim.odometry import NO_DRIFT
from localnav_ros.sim.zed_output import T_LINK_OPTICAL, ZedOutput


@pytest.fixture(scope="module")
def outputs(homes):
    h = homes[0]
    renderer = Renderer(h, ZED2I_640X360)
    zed = ZedOutput(ZED2I_640X360, seed=0, vio=NO_DRIFT)
    poses = [camera_pose(BodyPose(2.0 + 0.1 * k, 2.0, 0.3), 1.5) for k in range(3)]
    msgs = [zed.messages(renderer.render(T), T, 1_000_000_000 + k * 66_000_000) for k, T in enumerate(poses)]
    return poses, msgs, zed.static_messages(0), renderer.render(poses[-1])


def test_topics_and_types_follow_the_wrapper(outputs):
    _, msgs, static, _ = outputs
    by_topic = {m.topic: m for m in msgs[0]}
    assert set(by_topic) == {
        "/zed/zed_node/rgb/color/rect/image",
        "/zed/zed_node/rgb/color/rect/camera_info",
        "/zed/zed_node/depth/depth_registered",
        "/zed/zed_node/depth/camera_info",
        "/zed/zed_node/odom",
        "/localnav/semantics",
        "/tf",
    }
    assert by_topic["/zed/zed_node/rgb/color/rect/image"].msg.encoding == "bgra8"
    assert by_topic["/zed/zed_node/depth/depth_registered"].msg.encoding == "32FC1"
    assert by_topic["/localnav/semantics"].msg.encoding == "mono16"
    assert by_topic["/zed/zed_node/rgb/color/rect/image"].msg.header.frame_id == "zed_left_camera_frame_optical"
    tf_static = static[0].msg.transforms[0]
    assert (tf_static.header.frame_id, tf_static.child_frame_id) == ("zed_camera_link", "zed_left_camera_frame_optical")


def test_every_message_survives_cdr_serialisation(outputs):
    _, msgs, static, _ = outputs
    for m in msgs[0] + static:
        back = deserialize(serialize(m.msg, m.typename), m.typename)
        assert type(back).__name__ == type(m.msg).__name__


def test_images_hold_the_rendered_pixels(outputs):
    _, msgs, _, last = outputs
    by_topic = {m.topic: m.msg for m in msgs[-1]}
    assert np.array_equal(image_to_rgb(by_topic["/zed/zed_node/rgb/color/rect/image"]), last.rgb)
    assert np.array_equal(image_to_numpy(by_topic["/localnav/semantics"]), last.category)
    depth = depth_to_metres(by_topic["/zed/zed_node/depth/depth_registered"])
    ok = np.isfinite(depth) & np.isfinite(last.depth_m)
    assert ok.mean() > 0.5 and np.abs(depth[ok] - last.depth_m[ok]).max() < 0.5


def test_camera_info_carries_the_intrinsics(outputs):
    _, msgs, _, _ = outputs
    info = next(m.msg for m in msgs[0] if m.topic.endswith("rgb/color/rect/camera_info"))
    assert (info.width, info.height) == (640, 360) and np.allclose(info.k.reshape(3, 3), ZED2I_640X360.matrix)
    assert info.distortion_model == "plumb_bob" and np.allclose(info.p.reshape(3, 4)[:, :3], ZED2I_640X360.matrix)


def test_odometry_tracks_the_camera_link_from_its_first_pose(outputs):
    poses, msgs, _, _ = outputs
    odoms = [next(m.msg for m in frame if m.topic == "/zed/zed_node/odom") for frame in msgs]
    assert [(o.header.frame_id, o.child_frame_id) for o in odoms[:1]] == [("odom", "zed_camera_link")]
    links = [T @ invert(T_LINK_OPTICAL) for T in poses]
    for o, T in zip(odoms, links):
        assert np.allclose(pose_msg_to_matrix(o.pose.pose), invert(links[0]) @ T, atol=1e-6)
    tf = next(m.msg for m in msgs[-1] if m.topic == "/tf")
    assert [(x.header.frame_id, x.child_frame_id) for x in tf.transforms] == [("map", "odom"), ("odom", "zed_camera_link")]
    t = tf.transforms[1].transform
    T = pose_to_matrix(
        (t.translation.x, t.translation.y, t.translation.z), (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w)
    )
    assert np.allclose(T, invert(links[0]) @ links[-1], atol=1e-6)
