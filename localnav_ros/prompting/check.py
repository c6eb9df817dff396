"""The target check's question: is the object done() stops at, or navigate() reached, the goal?
(NavigatorConfig.check_before_done, check_on_arrival)

Small models keep up when the question is narrow: this one names a single object as the decision
prompt does (label_O(id)), its room, how far the agent stands from it, the objects right next to
it with their distances (a goal such as "a chair with a person sitting on it" is decided by
them, and the person on the next chair at a table is within 1 m too) and, for a colour goal, the
colour word the composer read for it, then asks for yes or no. The line markers
(OBJECTIVE, TARGET, "Objects within ... of it", QUESTION) are fixed, since the scripted teacher
reads them back (decider.prompt_view.read_check), and the objective and colour words are the
normal prompt style's; the question's wording is configured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from localnav_ros.prompting.colours import UNSURE
from localnav_ros.prompting.errors import PromptError
from localnav_ros.prompting.marks import Mark
from localnav_ros.prompting.text import object_token, room_token
from localnav_ros.prompting.wording import NORMAL_WORDING
from localnav_ros.scene_graph.types import SceneGraph, ground_distance_m

__all__ = ["CheckConfig", "check_text", "crop_around"]


@dataclass(frozen=True)
class CheckConfig:
    """The target check's wording and image.

    Attributes:
        question: the question line; {object} is the object as the prompt names it, {goal} the goal.
        near_radius_m: objects this close to the checked one (ground distance to its box) are listed.
        crop_px: side of the square cut from the set-of-marks frame around the object's mark, for a
            model that sees images (0: the whole frame).
    """

    question: str = "QUESTION: Is {object} {goal}? Answer yes or no."
    near_radius_m: float = 1.0
    crop_px: int = 240

    def __post_init__(self) -> None:
        if "{object}" not in self.question or "{goal}" not in self.question:
            raise PromptError(f"check question {self.question!r} must name {{object}} and {{goal}}")
        if not self.near_radius_m > 0 or self.crop_px < 0:
            raise PromptError(f"check near_radius_m={self.near_radius_m} must be positive and crop_px={self.crop_px} "
                              "zero or positive")


def check_text(graph: SceneGraph, object_id: int, goal: str, config: CheckConfig, colour: str | None = None) -> str:
    """The question about object_id of graph (stable ids), with its colour word (or UNSURE) when there is one.

    An object the graph no longer holds (the builder merged or dropped it) is named object_O(id)
    with nothing known about it, so the answer can only be no.
    """
    w = NORMAL_WORDING
    goal = " ".join(goal.split())
    obj = graph.objects.get(object_id)
    if obj is None:
        token = f"object_O({object_id})"
        target, near_tokens = f"{token}, no longer in the scene graph", []
    else:
        token = object_token(obj)
        word = w.colour_unsure if colour == UNSURE else colour
        named = w.object_colour.format(object=token, colour=word) if colour else token
        room = graph.rooms.get(obj.room_id) if obj.room_id is not None else None
        where = f" in {room_token(room.id)}" + (f" ({room.label})" if room.label else "") if room is not None else ""
        agent = graph.agent_position_m
        away = f", {ground_distance_m(obj, agent):.1f} m from you" if agent is not None else ""
        near = sorted((ground_distance_m(o, obj.position_m), o.id) for o in graph.objects.values() if o.id != object_id)
        target = f"{named}{where}{away}"
        near_tokens = [f"{object_token(graph.objects[i])} at {d:.1f} m" for d, i in near if d <= config.near_radius_m]
    return "\n".join([
        w.objective.format(goal=goal),
        f"TARGET: {target}",
        f"Objects within {config.near_radius_m:.1f} m of it: {', '.join(near_tokens) or w.none_word}",
        config.question.format(object=token, goal=goal),
    ])


def crop_around(image: np.ndarray, mark: Mark, side_px: int) -> np.ndarray:
    """The side_px square of image centred on mark, shifted to stay inside (the whole image for 0)."""
    height, width = image.shape[:2]
    if side_px == 0 or side_px >= min(height, width):
        return image
    u0 = int(np.clip(round(mark.u_px - side_px / 2), 0, width - side_px))
    v0 = int(np.clip(round(mark.v_px - side_px / 2), 0, height - side_px))
    return np.ascontiguousarray(image[v0 : v0 + side_px, u0 : u0 + side_px])
