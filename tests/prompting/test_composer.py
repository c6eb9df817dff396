"""The composer facade: text, images and valid ids together; determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from localnav_ros.prompting import Composer, ComposerConfig, PromptStyle, TextConfig
from localnav_ros.scene_graph.types import SceneGraph
from tests.prompting.scenes import box_object, camera_at, fixed_graph, fixed_history, grey_frame


def chair_camera() -> np.ndarray:
    """A camera in R(0) looking from the agent along +x at the chair O(1) and table O(2)."""
    return camera_at((0.2, 2.1, 0.45), 0.0)


def test_a_text_only_prompt_has_no_images_and_lists_every_object() -> None:
    prompt = Composer().compose(fixed_graph(), "a sofa", fixed_history())
    assert prompt.image is None and prompt.panorama is None and prompt.marks == ()
    assert prompt.valid_object_ids == (1, 2, 3, 5, 7) and prompt.valid_room_ids == (0, 1)
    assert "CAMERA IMAGE" not in prompt.text and "LOOKAROUND PANORAMA" not in prompt.text
    assert prompt.object_positions_m[3] == (7.0, 1.0, 0.4)
    assert prompt.style is PromptStyle.NORMAL and prompt.goal == "a sofa"


def test_the_camera_image_marks_what_the_text_says_is_marked() -> None:
    prompt = Composer().compose(fixed_graph(), "a sofa", frame=grey_frame(chair_camera()))
    assert prompt.image is not None and prompt.image.shape == (360, 640, 3)
    marked = sorted(m.object_id for m in prompt.marks)
    # From (0.2, 2.1) along +x every object is less than 45 degrees off the axis.
    assert marked == [1, 2, 3, 5, 7]
    assert "Marked ids: 1, 2, 3, 5, 7." in prompt.text
    away = Composer().compose(fixed_graph(), "a sofa", frame=grey_frame(camera_at((0.2, 2.1, 0.45), math.pi)))
    assert away.marks == () and "Marked ids: none." in away.text


def test_a_look_around_gives_a_panorama_and_its_paragraph() -> None:
    frames = [grey_frame(camera_at((2.0, 2.0, 1.0), math.radians(-90.0 * i)), stamp_ns=i) for i in range(4)]
    prompt = Composer().compose(fixed_graph(), "a sofa", panorama_frames=frames)
    assert prompt.panorama is not None and prompt.panorama.shape == (180, 4 * 320, 3)
    assert "look-around in R(0): 4 views" in prompt.text
    assert {m.object_id for _, m in prompt.panorama_marks} <= set(prompt.valid_object_ids)


def test_budget_cut_objects_are_not_valid_but_marked_ones_are() -> None:
    graph = SceneGraph(
        objects={i: box_object(i, "chair", (1.0 + 0.5 * i, 0.0, 0.45), 0.1, 0) for i in range(80)},
        rooms=fixed_graph().rooms,
        agent_position_m=(0.0, 0.0, 0.0),
    )
    # Looking along -y, 3 m beside the far end of the row: only the farthest chairs are in view.
    frame = grey_frame(camera_at((38.0, 3.0, 0.45), -math.pi / 2))
    config = ComposerConfig(text=TextConfig(token_budget=700))
    prompt = Composer(config).compose(graph, "a sofa", frame=frame)
    marked = {m.object_id for m in prompt.marks}
    assert prompt.omitted_objects > 0 and marked
    # Marked objects rank before nearer unmarked ones, so they are listed and valid; the rest
    # of the listed ones are the nearest.
    listed = set(prompt.valid_object_ids)
    assert marked <= listed
    nearest = sorted(listed - marked)
    assert nearest == list(range(len(nearest)))
    assert len(listed) == 80 - prompt.omitted_objects


def test_the_same_inputs_give_byte_identical_prompts() -> None:
    def run() -> tuple[str, bytes]:
        composer = Composer()
        composer.update_graph(fixed_graph())
        prompt = composer.compose(fixed_graph(), "a sofa", fixed_history(), frame=grey_frame(chair_camera()))
        return prompt.text, prompt.image.tobytes()

    assert run() == run()


@pytest.mark.parametrize("style", list(PromptStyle))
def test_each_style_composes(style: PromptStyle) -> None:
    prompt = Composer(ComposerConfig(text=TextConfig(style=style))).compose(fixed_graph(), "a sofa")
    assert prompt.style is style
    assert ("<REASONING>" in prompt.text) is (style is not PromptStyle.NO_COT)
    assert prompt.token_count > 0


def test_a_target_check_asks_about_one_object_with_its_room_distance_and_neighbours() -> None:
    goal = "a chair next to a dining table"
    prompt = Composer().compose_check(fixed_graph(), goal, 1, frame=grey_frame(chair_camera()))
    assert prompt.text.splitlines() == [
        "OBJECTIVE: Find and navigate to the closest: a chair next to a dining table",
        "TARGET: chair_O(1) in R(0), 0.2 m from you",
        "Objects within 1.0 m of it: dining_table_O(2) at 0.8 m",
        "QUESTION: Is chair_O(1) a chair next to a dining table? Answer yes or no.",
    ]
    assert (prompt.check_object_id, prompt.valid_object_ids, prompt.valid_room_ids) == (1, (1,), ())
    assert [m.object_id for m in prompt.marks] == [1]
    assert prompt.image is not None and prompt.image.shape == (240, 240, 3) and prompt.panorama is None


def test_a_target_check_on_an_object_the_graph_dropped_knows_nothing_of_it() -> None:
    prompt = Composer().compose_check(fixed_graph(), "a sofa", 42, frame=grey_frame(chair_camera()))
    assert "TARGET: object_O(42), no longer in the scene graph" in prompt.text
    assert prompt.valid_object_ids == () and prompt.marks == ()
    assert prompt.image is not None and prompt.image.shape == (360, 640, 3)  # the view, nothing marked


def test_the_check_question_is_configured() -> None:
    from localnav_ros.prompting.check import CheckConfig

    config = ComposerConfig(check=CheckConfig(question="Q: {object} = {goal}? yes/no"))
    assert Composer(config).compose_check(fixed_graph(), "a sofa", 3).text.endswith("Q: sofa_O(3) = a sofa? yes/no")
    with pytest.raises(Exception, match="must name"):
        CheckConfig(question="Is it the goal?")
