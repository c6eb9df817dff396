"""A prompt from the real Hydra scene graph of the uHumans2 apartment."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from localnav_ros.prompting import Composer
from localnav_ros.scene_graph.spark_io import load_scene_graph
from localnav_ros.scene_graph.types import SceneGraph
from localnav_ros.vocab import load_labelspace
from tests.prompting.scenes import camera_at, grey_frame


def hydra_scene_graph(realdata: Path) -> SceneGraph:
    """The apartment graph through the project's reader, the agent put at the room's centre."""
    folder = realdata / "spark_dsg"
    labels = load_labelspace(folder / "uhumans2_apartment_label_space.yaml")
    graph = load_scene_graph(folder / "apartment_dsg.json", labels)
    centre = graph.rooms[0].position_m
    return replace(graph, agent_position_m=(centre[0], centre[1], 1.0), current_room_id=0)


@pytest.fixture
def apartment(realdata: Path) -> SceneGraph:
    return hydra_scene_graph(realdata)


def test_the_apartment_prompt_lists_hydras_objects_in_its_room(apartment: SceneGraph) -> None:
    prompt = Composer().compose(apartment, "a chair")
    # Four objects hang off places that Hydra left outside R(0): they are listed as unassigned.
    assert "R(0): lamp_O(11), chair_O(61), lamp_O(84)\nUnassigned objects: chair_O(0), table_O(24), table_O(33), chair_O(56)\n" in prompt.text
    assert "Objects within 1.0 m: table_O(33), chair_O(61), chair_O(56)\n" in prompt.text
    assert "Current Location: R(0)" in prompt.text and "Valid room ids: R(0)." in prompt.text
    assert prompt.valid_object_ids == (0, 11, 24, 33, 56, 61, 84) and prompt.valid_room_ids == (0,)


def test_a_camera_in_the_apartment_marks_the_chair_it_faces(apartment: SceneGraph) -> None:
    chair = np.array(apartment.objects[0].position_m)
    eye = np.array([-10.9, -4.4, chair[2]])
    yaw = math.atan2(chair[1] - eye[1], chair[0] - eye[0])
    prompt = Composer().compose(apartment, "a chair", frame=grey_frame(camera_at(tuple(eye), yaw)))
    by_id = {m.object_id: m for m in prompt.marks}
    assert (by_id[0].u_px, by_id[0].v_px) == pytest.approx((319.5, 179.5), abs=1e-6)
    assert 33 not in by_id  # the table at x = -9.9 is behind this camera


def test_renumbered_hydra_rooms_and_objects_keep_their_prompt_ids(apartment: SceneGraph) -> None:
    composer = Composer()
    first = composer.compose(apartment, "a chair")
    renumbered = replace(
        apartment,
        objects={
            o.id + 1000: replace(o, id=o.id + 1000, room_id=None if o.room_id is None else 5)
            for o in apartment.objects.values()
        },
        rooms={5: replace(apartment.rooms[0], id=5)},
        current_room_id=5,
    )
    second = composer.compose(renumbered, "a chair")
    assert second.text == first.text
    assert second.source_ids.rooms == {5: 0}


def test_without_a_current_room_the_agent_is_placed_by_the_nearest_place(apartment: SceneGraph) -> None:
    hydra_as_sent = replace(apartment, current_room_id=None)
    assert "Current Location: R(0)" in Composer().compose(hydra_as_sent, "a chair").text
    far_away = replace(hydra_as_sent, agent_position_m=(40.0, 40.0, 1.0))
    assert "Current Location: Unknown" in Composer().compose(far_away, "a chair").text
