"""The prompt text of the paper's appendix figure, fitted to a token budget.

Sections come from wording.py; this module fills them from a scene graph whose ids are already
the stable VLM-facing ones. Object lists are the only part that grows with the building, so they
alone are bounded: objects are ranked (those matching the goal first, then those marked in an
image, then nearest to the agent, then by id) and the longest prefix of that ranking whose
prompt fits the budget is listed, whole entries only, with a count of what was left out. Entries
keep their room and id order on the page so that the text changes little between decisions.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from localnav_ros.navigator.history import HistoryEntry, recent_lines
from localnav_ros.prompting.colours import UNSURE
from localnav_ros.prompting.errors import PromptError
from localnav_ros.prompting.tokens import TokenCounter, estimate_tokens
from localnav_ros.prompting.wording import WORDINGS, PromptStyle, Wording
from localnav_ros.scene_graph.types import ObjectNode, SceneGraph, ground_distance_m


class SectionOrder(str, Enum):
    """Where the sections that change at every decision go.

    PAPER is the appendix figure's order: role, objective, current state, history, the rooms and
    their objects, the images, actions, rules, response format. Only the text before the current
    state is the same from one decision to the next, so llama.cpp can keep little of its KV cache.
    CACHE_FRIENDLY puts what stays the same within an episode first (role, objective, actions,
    response format), then the rules (they name the rooms found so far), the rooms and their
    objects, and last what changes at every decision (current state, history, images).
    """

    PAPER = "paper"
    CACHE_FRIENDLY = "cache_friendly"


@dataclass(frozen=True)
class TextConfig:
    """What goes into the prompt text.

    Attributes:
        style: normal, caveman or no_cot.
        section_order: paper (the default) or cache_friendly (SectionOrder).
        token_budget: the whole text must fit in this many tokens (by the composer's counter).
        near_radius_m: "Objects within" radius, ground-plane distance to the object's box.
        max_history: at most this many past actions are shown.
    """

    style: PromptStyle = PromptStyle.NORMAL
    section_order: SectionOrder = SectionOrder.PAPER
    token_budget: int = 1500
    near_radius_m: float = 1.0
    max_history: int = 8


@dataclass(frozen=True)
class ImageSummary:
    """What an attached image shows, for its paragraph: marked object ids, views, where."""

    marked_object_ids: tuple[int, ...]
    views: int = 1
    room_id: int | None = None


@dataclass(frozen=True)
class PromptText:
    """The text and what it lists.

    Attributes:
        text: the prompt.
        token_count: its length by the counter used.
        listed_object_ids: every object id the text names, ascending.
        room_ids: every room id the text names, ascending.
        omitted_objects: objects left out to fit the budget.
    """

    text: str
    token_count: int
    listed_object_ids: tuple[int, ...]
    room_ids: tuple[int, ...]
    omitted_objects: int


def object_token(obj: ObjectNode) -> str:
    """The VLM-facing name of an object, label_O(id), with spaces in the label as underscores."""
    label = "_".join(obj.label.split()) or "object"
    return f"{label}_O({obj.id})"


def room_token(room_id: int) -> str:
    """The VLM-facing name of a room, R(id)."""
    return f"R({room_id})"


def text_words(text: str) -> set[str]:
    """Lower-case words of text with a plural 's' dropped, for matching labels to the goal."""
    return {w[:-1] if len(w) > 3 and w.endswith("s") else w for w in re.findall(r"[a-z]+", text.lower())}


def matches_goal(label: str, goal_words: set[str]) -> bool:
    """Whether a word of an object label (3+ letters) is one of the goal's words (see text_words)."""
    return any(len(w) >= 3 and w in goal_words for w in text_words(label))


def rank_objects(graph: SceneGraph, goal: str, marked: frozenset[int] = frozenset()) -> list[ObjectNode]:
    """Objects in the order the budget keeps them: goal matches, marked in an image, nearest, by id."""
    agent = graph.agent_position_m
    goal_words = text_words(goal)
    relevant = {label: matches_goal(label, goal_words) for label in {o.label for o in graph.objects.values()}}

    def key(obj: ObjectNode) -> tuple[bool, bool, float, int]:
        dist = ground_distance_m(obj, agent) if agent is not None else math.inf
        return (not relevant[obj.label], obj.id not in marked, dist, obj.id)

    return sorted(graph.objects.values(), key=key)


def _join(tokens: Sequence[str], wording: Wording) -> str:
    return ", ".join(tokens) if tokens else wording.none_word


@dataclass(frozen=True)
class _Page:
    """The prompt split where the budget acts: fixed text around the object lists.

    groups holds (line template, members as (id, name)) per room, then the unassigned objects;
    a template has one {objects} slot.
    """

    head: str
    tail: str
    groups: tuple[tuple[str, tuple[tuple[int, str], ...]], ...]
    always_listed: frozenset[int]
    wording: Wording


def _page(
    graph: SceneGraph,
    goal: str,
    history_lines: Sequence[str],
    config: TextConfig,
    camera: ImageSummary | None,
    panorama: ImageSummary | None,
    colours: dict[int, str],
) -> _Page:
    """Everything of the prompt that does not depend on which objects the budget keeps."""
    w = WORDINGS[config.style]
    names = {o.id: object_token(o) for o in graph.objects.values()}
    for object_id, colour in colours.items():
        if object_id in names:
            word = w.colour_unsure if colour == UNSURE else colour
            names[object_id] = w.object_colour.format(object=names[object_id], colour=word)
    agent = graph.agent_position_m
    here = graph.current_room_id
    location = room_token(here) if here is not None and here in graph.rooms else w.location_unknown
    near: list[tuple[float, int]] = []
    if agent is not None:
        distances = ((ground_distance_m(o, agent), o.id) for o in graph.objects.values())
        near = sorted((d, i) for d, i in distances if d <= config.near_radius_m)
    state = [
        [
            w.state_header,
            w.location.format(room=location),
            w.nearby.format(radius_m=config.near_radius_m, objects=_join([names[i] for _, i in near], w)),
        ],
        [w.history_header, *(f"- {line}" for line in history_lines)] if history_lines else [w.history_empty],
    ]
    members: dict[int | None, list[tuple[int, str]]] = {r: [] for r in graph.rooms}
    for obj in sorted(graph.objects.values(), key=lambda o: o.id):
        members.setdefault(obj.room_id if obj.room_id in graph.rooms else None, []).append((obj.id, names[obj.id]))
    groups = [
        (w.room_line.format(room=room_token(r.id) + (f" ({r.label})" if r.label else ""), objects="{objects}"),
         tuple(members[r.id]))
        for r in graph.rooms.values()
    ]
    if members.get(None):
        groups.append((w.unassigned, tuple(members[None])))
    images = []
    marked: set[int] = set()
    if camera is not None:
        images.append([w.camera.format(ids=_join([str(i) for i in camera.marked_object_ids], w))])
        marked |= set(camera.marked_object_ids)
    if panorama is not None:
        room = panorama.room_id
        where = w.panorama_where.format(room=room_token(room)) if room is not None and room in graph.rooms else ""
        which = w.image_ordinals[1 if camera is not None else 0]
        ids = _join([str(i) for i in panorama.marked_object_ids], w)
        images.append([w.panorama.format(which=which, where=where, views=panorama.views, ids=ids)])
        marked |= set(panorama.marked_object_ids)
    actions = [w.actions_header, *(a.format(radius_m=config.near_radius_m) for a in w.actions)]
    room_ids = _join([room_token(r) for r in graph.rooms], w)
    rules = [w.rules_header, *(r.format(room_ids=room_ids) for r in w.rules)]
    response = [w.format_header, *w.format_lines]
    intro = [[w.role], [w.objective.format(goal=goal)]]
    if config.section_order is SectionOrder.CACHE_FRIENDLY:
        head, tail = [*intro, actions, response, rules], [*state, *images]
    else:
        head, tail = [*intro, *state], [*images, actions, rules, response]
    return _Page(
        head="\n\n".join("\n".join(lines) for lines in head),
        tail="\n\n".join("\n".join(lines) for lines in tail),
        groups=tuple(groups),
        always_listed=frozenset({i for _, i in near} | (marked & set(names))),
        wording=w,
    )


def _render(page: _Page, kept: set[int]) -> tuple[str, int, set[int]]:
    """The prompt with only the kept objects in the lists, how many were left out, every id named."""
    w = page.wording
    lines = [w.rooms_header]
    omitted = 0
    for template, members in page.groups:
        shown = [name for i, name in members if i in kept]
        hidden = len(members) - len(shown)
        omitted += hidden
        entries = shown + ([w.room_more.format(count=hidden)] if hidden else [])
        # replace, not format: a room label may hold braces.
        lines.append(template.replace("{objects}", ", ".join(entries) or w.room_empty))
    if omitted:
        lines.append(w.omitted.format(count=omitted))
    listed = {i for _, members in page.groups for i, _ in members if i in kept} | page.always_listed
    return page.head + "\n\n" + "\n".join(lines) + "\n\n" + page.tail + "\n", omitted, listed


def prompt_text(
    graph: SceneGraph,
    goal: str,
    history: Sequence[HistoryEntry | str] = (),
    config: TextConfig | None = None,
    counter: TokenCounter = estimate_tokens,
    camera: ImageSummary | None = None,
    panorama: ImageSummary | None = None,
    colours: dict[int, str] | None = None,
) -> PromptText:
    """The prompt for graph (stable ids) and goal, its object lists cut to config.token_budget.

    history holds past actions, oldest first; the last config.max_history are shown. colours
    gives objects a colour word (prompting.colours, UNSURE written as unclear) after their name.

    Raises:
        PromptError: the goal is empty, or the prompt without any listed object already exceeds
            the budget.
    """
    config = config or TextConfig()
    goal = " ".join(goal.split())
    if not goal:
        raise PromptError("goal text is empty; pass the object to find, e.g. 'a sofa'")
    lines = recent_lines(history, config.max_history)
    marked = frozenset(i for s in (camera, panorama) if s is not None for i in s.marked_object_ids)
    ranked = [o.id for o in rank_objects(graph, goal, marked)]
    page = _page(graph, goal, lines, config, camera, panorama, colours or {})

    def attempt(k: int) -> tuple[str, int, int, set[int]]:
        text, omitted, listed = _render(page, set(ranked[:k]))
        return text, counter(text), omitted, listed

    best = attempt(len(ranked))
    if best[1] > config.token_budget:
        floor = attempt(0)
        if floor[1] > config.token_budget:
            raise PromptError(
                f"the prompt needs {floor[1]} tokens without any object listed, over the token "
                f"budget of {config.token_budget}; raise token_budget"
            )
        # Binary search for the largest k that fits. The count grows with k except where a room's
        # "+N more" note disappears, so the k found may be an entry short of the best, but every
        # accepted candidate was counted and fits.
        lo, best = 0, floor
        hi = len(ranked) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            trial = attempt(mid)
            if trial[1] <= config.token_budget:
                lo, best = mid, trial
            else:
                hi = mid - 1
    text, count, omitted, listed = best
    return PromptText(
        text=text,
        token_count=count,
        listed_object_ids=tuple(sorted(listed)),
        room_ids=tuple(sorted(graph.rooms)),
        omitted_objects=omitted,
    )
