"""Decision inputs, per-request seeds, and the image data URLs prompts carry."""

import base64

import cv2
import numpy as np
import pytest

from localnav_ros.decider import DeciderError, DecisionInput, result_from_text, seed_for_request
from localnav_ros.decider.chat import build_messages, image_data_url


def test_a_request_seed_is_stable_and_depends_on_run_seed_and_request():
    seed = seed_for_request(3, "ep0-q1")
    assert seed == seed_for_request(3, "ep0-q1")
    assert len({seed, seed_for_request(4, "ep0-q1"), seed_for_request(3, "ep0-q2")}) == 3
    assert all(1 <= seed_for_request(s, str(s)) < 2**31 for s in range(200))


def test_an_image_becomes_a_lossless_png_data_url():
    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, (5, 7, 3), dtype=np.uint8)
    url = image_data_url(image)
    png = np.frombuffer(base64.b64decode(url.removeprefix("data:image/png;base64,")), np.uint8)
    assert np.array_equal(cv2.imdecode(png, cv2.IMREAD_COLOR)[:, :, ::-1], image)


def test_a_non_rgb_image_is_refused():
    with pytest.raises(DeciderError, match=r"shape \(4, 4\) and dtype float32 is not HxWx3 uint8"):
        image_data_url(np.zeros((4, 4), np.float32))


def test_messages_hold_the_frame_then_the_panorama_then_the_text():
    frame, panorama = np.zeros((2, 2, 3), np.uint8), np.full((2, 8, 3), 9, np.uint8)
    inp = DecisionInput(text="go", image_rgb=frame, panorama_rgb=panorama)
    parts = build_messages(inp, with_images=True)[0]["content"]
    assert [p["type"] for p in parts] == ["image_url", "image_url", "text"]
    assert parts[1]["image_url"]["url"] == image_data_url(panorama)
    assert build_messages(inp, with_images=False) == [{"role": "user", "content": "go"}]


def test_a_result_carries_the_parse_and_the_cost():
    inp = DecisionInput(text="", valid_room_ids=frozenset({4}))
    result = result_from_text("<ACTION>explore(R(4))</ACTION>", inp, "x", prompt_tokens=9)
    assert (result.action, result.argument, result.valid, result.prompt_tokens) == ("explore", "4", True, 9)
