"""The prompt_composer node in-process: streams in, one Prompt per DecisionRequest out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from localnav_ros.geometry import make_transform
from localnav_ros.msgs import header, image_to_numpy, make, matrix_to_pose_msg, ns_to_stamp, numpy_to_image
from localnav_ros.prompting import LlamaTokenCounter
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.scene_graph.spark_io import to_dsg_bytes
from nodes.prompt_composer import PromptComposerNode
from tests.prompting.scenes import K_640, fixed_graph

S = 1_000_000_000


def link_pose(x: float, y: float, yaw_rad: float) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return make_transform(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), (x, y, 0.45))


def publish_view(runtime: InProcessRuntime, stamp_ns: int, yaw_rad: float) -> None:
    """Odometry, depth and rgb of the camera at the agent's spot in R(0), looking along yaw_rad."""
    odom = make("nav_msgs/msg/Odometry", header=header(stamp_ns, "odom"), child_frame_id="zed_camera_link")
    odom.pose.pose = matrix_to_pose_msg(link_pose(0.2, 2.1, yaw_rad))
    runtime.publish("/zed/zed_node/odom", odom, stamp_ns)
    depth = np.full((360, 640), np.nan, dtype=np.float32)
    runtime.publish("/zed/zed_node/depth/depth_registered", numpy_to_image(depth, "32FC1", header(stamp_ns, "cam")), stamp_ns)
    bgra = np.full((360, 640, 4), 80, dtype=np.uint8)
    runtime.publish("/zed/zed_node/rgb/color/rect/image", numpy_to_image(bgra, "bgra8", header(stamp_ns, "cam")), stamp_ns)


@pytest.fixture
def setup():
    runtime = InProcessRuntime()
    node = PromptComposerNode(runtime, optical_offset_m=[0.0, 0.0, 0.0])
    prompts = []
    runtime.subscribe("/localnav/prompt", prompts.append)
    runtime.publish("/zed/zed_node/rgb/color/rect/camera_info",
                    make("sensor_msgs/msg/CameraInfo", width=640, height=360, k=K_640.reshape(-1)), 0)
    graph = fixed_graph()
    dsg = make("hydra_msgs/msg/DsgUpdate", header=header(0, "odom"), full_update=True,
               layer_contents=np.frombuffer(to_dsg_bytes(graph), dtype=np.uint8))
    runtime.publish("/localnav/dsg", dsg, 1)
    return runtime, node, prompts


def request(start_ns: int = 0, end_ns: int = 0):
    return make("localnav_msgs/msg/DecisionRequest", request_id="q1", task_id="t1", goal_text="a sofa",
                history=["navigate(2): reached"], lookaround_start=ns_to_stamp(start_ns), lookaround_end=ns_to_stamp(end_ns))


def test_a_request_gets_a_prompt_with_the_marked_camera_image(setup) -> None:
    runtime, node, prompts = setup
    publish_view(runtime, 1 * S, 0.0)
    runtime.publish("/localnav/decision_request", request(), 2 * S)
    runtime.spin_until(3 * S)
    (prompt,) = prompts
    assert (prompt.request_id, prompt.task_id, prompt.goal_text, prompt.style) == ("q1", "t1", "a sofa", "normal")
    assert "sofa_O(3)" in prompt.text and "- navigate(2): reached" in prompt.text
    assert "Marked ids: 1, 2, 3, 5, 7." in prompt.text and "LOOKAROUND PANORAMA" not in prompt.text
    assert prompt.image.encoding == "rgb8" and image_to_numpy(prompt.image).shape == (360, 640, 3)
    assert prompt.panorama.width == 0
    assert list(prompt.valid_object_ids) == [1, 2, 3, 5, 7] and list(prompt.valid_room_ids) == [0, 1]
    assert node.dropped == {}


def test_a_look_around_window_gives_the_panorama(setup) -> None:
    runtime, node, prompts = setup
    for i in range(8):
        publish_view(runtime, (10 + i) * S, -i * math.pi / 4)
    runtime.publish("/localnav/decision_request", request(10 * S, 17 * S), 18 * S)
    runtime.spin_until(19 * S)
    (prompt,) = prompts
    panorama = image_to_numpy(prompt.panorama)
    assert panorama.shape == (180, 6 * 320, 3)
    assert "LOOKAROUND PANORAMA: The second image" in prompt.text and "6 views" in prompt.text


def test_the_marked_image_and_the_panorama_are_also_plain_images_for_rviz(setup) -> None:
    runtime, node, prompts = setup
    marks, panoramas = [], []
    runtime.subscribe("/localnav/prompt/image", marks.append)
    runtime.subscribe("/localnav/prompt/panorama", panoramas.append)
    publish_view(runtime, 1 * S, 0.0)
    runtime.publish("/localnav/decision_request", request(), 2 * S)
    runtime.spin_until(3 * S)
    assert len(marks) == 1 and not panoramas  # no look-around: no panorama image either
    np.testing.assert_array_equal(image_to_numpy(marks[0]), image_to_numpy(prompts[0].image))
    for i in range(8):
        publish_view(runtime, (10 + i) * S, -i * math.pi / 4)
    runtime.publish("/localnav/decision_request", request(10 * S, 17 * S), 18 * S)
    runtime.spin_until(19 * S)
    assert len(panoramas) == 1 and image_to_numpy(panoramas[0]).shape == (180, 6 * 320, 3)


def test_bad_input_is_counted_not_raised(setup) -> None:
    runtime, node, prompts = setup
    runtime.publish("/localnav/dsg", make("hydra_msgs/msg/DsgUpdate", layer_contents=np.arange(10, dtype=np.uint8)), 2)
    runtime.publish("/localnav/decision_request", request(5 * S, 6 * S), 7 * S)
    runtime.spin_until(8 * S)
    assert node.dropped["bad_dsg"] == 1 and node.dropped["no_lookaround_frames"] == 1
    (prompt,) = prompts  # still answered, on the last good graph, without images
    assert "sofa_O(3)" in prompt.text and prompt.image.width == 0
    assert runtime.stats().callbacks and all(c.errors == 0 for c in runtime.stats().callbacks.values())


def test_every_composer_setting_is_a_declared_parameter() -> None:
    node = PromptComposerNode(InProcessRuntime(), style="caveman", token_budget=900, object_match_radius_m=0.8,
                              panorama_views=4, occlusion_tolerance_m=0.5, frame_keep_rate_hz=3.0)
    config = node.composer.config
    assert config.text.style.value == "caveman" and config.text.token_budget == 900
    assert config.stable_ids.object_radius_m == 0.8 and config.panorama.views == 4
    assert config.marks.occlusion_tolerance_m == 0.5 and node.frames.config.keep_rate_hz == 3.0
    assert node.get_parameter("room_match_min_place_overlap").value == 0.3


def test_the_budget_can_count_with_the_embedded_models_tokenizer() -> None:
    node = PromptComposerNode(InProcessRuntime(), tokenizer_gguf_path="smollm2")
    assert isinstance(node.composer.counter, LlamaTokenCounter)
