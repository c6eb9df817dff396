"""The composer facade: scene graph, goal, history and images in, one ComposedPrompt out.

It owns the state of prompting, the StableIds mapper and the colour votes of a colour goal's
candidates, so a caller feeds it every graph update in order (update_graph) and asks for a prompt
when a decision is due (compose), or a target check's question (compose_check). Everything else
is a pure function of the inputs: the same inputs in the same order give byte-identical text and
images.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from localnav_ros.navigator.history import HistoryEntry
from localnav_ros.prompting.check import CheckConfig, check_text, crop_around
from localnav_ros.prompting.colours import ColourConfig, goal_colour, name_from_counts, object_votes
from localnav_ros.prompting.marks import CameraFrame, Mark, MarksConfig, set_of_marks
from localnav_ros.prompting.panorama import PanoramaConfig, stitch_panorama
from localnav_ros.prompting.stable_ids import IdMapping, StableIds, StableIdsConfig
from localnav_ros.prompting.text import ImageSummary, TextConfig, matches_goal, prompt_text, text_words
from localnav_ros.prompting.tokens import TokenCounter, estimate_tokens
from localnav_ros.prompting.wording import PromptStyle
from localnav_ros.scene_graph.types import SceneGraph, Vec3

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ComposerConfig:
    """Every setting of the composer, one frozen value built at the edge (node, CLI, bench).

    Attributes:
        text: style, token budget, near radius, history length.
        marks: visibility and drawing of the set-of-marks.
        panorama: number and size of the look-around views.
        stable_ids: matching tolerances for stable ids.
        colours: how the colour words of a colour goal's candidates are named.
        check: the target check's question and image.
        image_width_px: width of the marked camera image.
        image_height_px: height of the marked camera image.
        locate_radius_m: when the graph names no current room (Hydra's do not), the agent is in
            the room of the nearest place within this ground distance.
    """

    text: TextConfig = field(default_factory=TextConfig)
    marks: MarksConfig = field(default_factory=MarksConfig)
    panorama: PanoramaConfig = field(default_factory=PanoramaConfig)
    stable_ids: StableIdsConfig = field(default_factory=StableIdsConfig)
    colours: ColourConfig = field(default_factory=ColourConfig)
    check: CheckConfig = field(default_factory=CheckConfig)
    image_width_px: int = 640
    image_height_px: int = 360
    locate_radius_m: float = 1.5


def agent_room(graph: SceneGraph, max_distance_m: float) -> int | None:
    """The room of the place nearest the agent on the ground plane within max_distance_m, or None."""
    if graph.agent_position_m is None:
        return None
    x, y = graph.agent_position_m[0], graph.agent_position_m[1]
    rooms = [(math.hypot(p.position_m[0] - x, p.position_m[1] - y), p.id, p.room_id) for p in graph.places.values()
             if p.room_id is not None and p.room_id in graph.rooms]
    distance_m, _, room = min(rooms, default=(math.inf, 0, None))
    return room if distance_m <= max_distance_m else None


@dataclass(frozen=True)
class ComposedPrompt:
    """One prompt for the decider, with everything needed to act on its answer.

    Attributes:
        text: the prompt text.
        style: the style it was written in.
        goal: the goal text as shown.
        image: the marked camera image (image_height_px, image_width_px, 3) uint8 RGB, or None.
        panorama: the marked panorama, uint8 RGB, or None.
        valid_object_ids: stable ids of every object the text names (listed or marked), ascending.
        valid_room_ids: stable ids of every room, ascending.
        token_count: the text's length by the composer's counter.
        omitted_objects: objects left out of the text to fit the budget.
        marks: the camera image's marks.
        panorama_marks: (view index, mark) pairs of the panorama.
        object_positions_m: map-frame position of each valid object, by stable id.
        room_positions_m: map-frame position of each valid room, by stable id.
        source_ids: the update's source-to-stable id maps, to resolve an answer in the source graph.
        check_object_id: the object a target check asks about (compose_check); None for a decision.
    """

    text: str
    style: PromptStyle
    goal: str
    image: np.ndarray | None
    panorama: np.ndarray | None
    valid_object_ids: tuple[int, ...]
    valid_room_ids: tuple[int, ...]
    token_count: int
    omitted_objects: int
    marks: tuple[Mark, ...]
    panorama_marks: tuple[tuple[int, Mark], ...]
    object_positions_m: dict[int, Vec3]
    room_positions_m: dict[int, Vec3]
    source_ids: IdMapping
    check_object_id: int | None = None


class Composer:
    """Builds set-of-marks prompts; keeps VLM-facing ids stable across the graphs it is fed."""

    def __init__(self, config: ComposerConfig | None = None, counter: TokenCounter = estimate_tokens) -> None:
        """A composer with no graph seen yet; counter measures the token budget."""
        self.config = config or ComposerConfig()
        self.counter = counter
        self.stable_ids = StableIds(self.config.stable_ids)
        self.colour_votes: dict[int, np.ndarray] = {}

    def reset(self) -> None:
        """Forget every stable id and colour seen (a new episode in another building)."""
        self.stable_ids.reset()
        self.colour_votes.clear()

    def candidate_colours(self, graph: SceneGraph, goal: str, frames: Sequence[CameraFrame]) -> dict[int, str]:
        """Colour words of a colour goal's candidates (objects whose label matches it), by stable id.

        The votes of every frame composed so far add up per object, so a candidate keeps the colour
        seen in a look-around after it has left the view, and a close look outweighs a far one.
        Objects whose box never showed enough pixels get no word; goals without a colour get none
        at all, so their prompts stay as they were.
        """
        if goal_colour(goal) is None:
            return {}
        words = text_words(goal)
        candidates = [o for o in graph.objects.values() if matches_goal(o.label, words)]
        for object_id, counts in object_votes(candidates, frames, self.config.colours).items():
            self.colour_votes[object_id] = self.colour_votes.get(object_id, 0) + counts
        return {
            o.id: name_from_counts(self.colour_votes[o.id], self.config.colours)
            for o in candidates
            if self.colour_votes[o.id].sum() >= self.config.colours.min_pixels
        }

    def update_graph(self, graph: SceneGraph) -> tuple[SceneGraph, IdMapping]:
        """The graph with stable ids; call it for every graph update, in order."""
        return self.stable_ids.update(graph)

    def compose(
        self,
        graph: SceneGraph,
        goal: str,
        history: Sequence[HistoryEntry | str] = (),
        frame: CameraFrame | None = None,
        panorama_frames: Sequence[CameraFrame] = (),
    ) -> ComposedPrompt:
        """The prompt for the latest graph (source ids; it passes through update_graph first).

        Args:
            graph: the latest scene graph, as the source wrote it.
            goal: the object to find, e.g. "a sofa".
            history: past actions, oldest first (entries or ready lines); the last few are shown.
            frame: the current camera frame, or None for a text-only prompt.
            panorama_frames: the look-around frames, any order; empty when there was none.
        """
        cfg = self.config
        stable, mapping = self.update_graph(graph)
        if stable.current_room_id is None:
            stable = replace(stable, current_room_id=agent_room(stable, cfg.locate_radius_m))
        image, marks = None, ()
        if frame is not None:
            image, marks = set_of_marks(stable, frame, cfg.image_width_px, cfg.image_height_px, cfg.marks)
        panorama = stitch_panorama(stable, panorama_frames, cfg.panorama, cfg.marks) if panorama_frames else None
        camera_summary = ImageSummary(tuple(sorted(m.object_id for m in marks))) if frame is not None else None
        panorama_summary = (
            ImageSummary(panorama.marked_object_ids, views=len(panorama.stamps_ns), room_id=stable.current_room_id)
            if panorama is not None
            else None
        )
        frames = ([frame] if frame is not None else []) + list(panorama_frames)
        text = prompt_text(
            stable,
            goal,
            history,
            cfg.text,
            self.counter,
            camera=camera_summary,
            panorama=panorama_summary,
            colours=self.candidate_colours(stable, goal, frames),
        )
        if text.omitted_objects:
            logger.debug(
                "left %d objects out of the prompt to fit %d tokens", text.omitted_objects, cfg.text.token_budget
            )
        return ComposedPrompt(
            text=text.text,
            style=cfg.text.style,
            goal=" ".join(goal.split()),
            image=image,
            panorama=panorama.image if panorama is not None else None,
            valid_object_ids=text.listed_object_ids,
            valid_room_ids=text.room_ids,
            token_count=text.token_count,
            omitted_objects=text.omitted_objects,
            marks=marks,
            panorama_marks=panorama.marks if panorama is not None else (),
            object_positions_m={i: stable.objects[i].position_m for i in text.listed_object_ids},
            room_positions_m={i: stable.rooms[i].position_m for i in text.room_ids},
            source_ids=mapping,
        )

    def compose_check(
        self, graph: SceneGraph, goal: str, object_id: int, frame: CameraFrame | None = None
    ) -> ComposedPrompt:
        """The target check's question about object_id (a stable id) on the latest graph (source ids),
        with the set-of-marks crop around that object when the frame shows it, else the frame itself."""
        cfg = self.config
        stable, mapping = self.update_graph(graph)
        image, marks = None, ()
        if frame is not None:
            only = replace(stable, objects={i: o for i, o in stable.objects.items() if i == object_id})
            image, marks = set_of_marks(only, frame, cfg.image_width_px, cfg.image_height_px, cfg.marks)
            if marks:
                image = crop_around(image, marks[0], cfg.check.crop_px)
        # The votes of the frames composed so far: this frame was counted by the decision just before.
        colour = self.candidate_colours(stable, goal, ()).get(object_id)
        text = check_text(stable, object_id, goal, cfg.check, colour)
        valid = (object_id,) if object_id in stable.objects else ()
        return ComposedPrompt(
            text=text, style=cfg.text.style, goal=" ".join(goal.split()), image=image, panorama=None,
            valid_object_ids=valid, valid_room_ids=(), token_count=self.counter(text), omitted_objects=0,
            marks=tuple(marks), panorama_marks=(), object_positions_m={i: stable.objects[i].position_m for i in valid},
            room_positions_m={}, source_ids=mapping, check_object_id=object_id,
        )
