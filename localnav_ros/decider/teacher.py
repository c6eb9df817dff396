"""A scripted teacher: decides from what the prompt shows plus common-sense priors.

It is the simulator's stand-in for the paper's large teacher model and the source of SFT traces.
It reads only the prompt text (localnav_ros.decider.prompt_view), never ground truth: the goal
object is navigated to when the scene graph lists it, rooms are explored in order of how likely
they hold the goal (an object-room co-occurrence table: beds in bedrooms, bathtubs near toilets),
and find_new_rooms() extends the graph when no known room is promising. Goals with a relation
("a chair with a person sitting on it") are checked on arrival against the objects within reach.
Goals with a colour ("a blue table") use the colour words the prompt gives candidates: one seen
in another colour is ruled out, one seen in the goal's colour goes first, and one whose colour is
unclear or unseen stays possible and is checked on arrival, when it fills the view.
A target check (is the object done() stops at the goal?) is answered by the same rules: its
label is the goal's, the goal's context is next to it (on it, within on_radius_m, for a goal that
says "on it"), and it is not seen in another colour.
The answer is written in the paper's response format with varied, grounded wording; by config
the wording is fixed and the reasoning opens with the goal's listed objects and the last action
(TeacherConfig).
"""

from __future__ import annotations

import math
import random
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from localnav_ros.decider.config import TeacherConfig
from localnav_ros.decider.prompt_view import PromptView, read_check, read_prompt
from localnav_ros.decider.types import DecisionInput, DecisionResult, result_from_text, seed_for_request
from localnav_ros.prompting import goal_colour
from localnav_ros.vocab import NAMED_COLOURS_RGB

# Room type -> objects that reveal it (common sense, independent of the simulator's generator).
ROOM_CUES: dict[str, tuple[str, ...]] = {
    "bedroom": ("bed", "chest_of_drawers", "wardrobe", "nightstand", "clothes"),
    "bathroom": ("toilet", "bathtub", "shower", "sink", "towel", "mirror"),
    "kitchen": ("stove", "refrigerator", "oven", "microwave", "kitchen_cabinet", "appliances", "counter"),
    "living room": ("sofa", "tv_monitor", "fireplace", "piano", "cushion", "coffee_table"),
    "dining room": ("dining_table", "table", "chair"),
    "office": ("desk", "laptop", "bookshelf", "shelving"),
}
# Goal label -> room types where it is usually found, most likely first.
GOAL_ROOMS: dict[str, tuple[str, ...]] = {
    "bed": ("bedroom",), "bathtub": ("bathroom",), "toilet": ("bathroom",), "shower": ("bathroom",),
    "towel": ("bathroom",), "sink": ("bathroom", "kitchen"), "sofa": ("living room",),
    "tv_monitor": ("living room", "bedroom"), "piano": ("living room",), "fireplace": ("living room",),
    "refrigerator": ("kitchen",), "stove": ("kitchen",), "oven": ("kitchen",), "microwave": ("kitchen",),
    "table": ("dining room", "kitchen", "living room"), "dining_table": ("dining room", "kitchen"),
    "chair": ("dining room", "office", "kitchen"), "person": ("dining room", "living room", "kitchen"),
    "desk": ("office", "bedroom"), "laptop": ("office", "bedroom"), "bookshelf": ("office", "living room"),
    "plant": ("living room", "office"), "potted_plant": ("living room", "office"),
    "chest_of_drawers": ("bedroom",), "cushion": ("living room", "bedroom"),
}
_Pick = Callable[[Sequence[str]], str]
_ARTICLES = re.compile(r"\b(a|an|the)\b")
_ON_IT = re.compile(r" on (it|them) ")
_HISTORY_LINE = re.compile(r"^(navigate|explore|find_new_rooms|done)\(([^:]*)\):\s*(.*)$")


@dataclass(frozen=True)
class GoalSpec:
    """The goal as labels: the object to reach, the ones that must be next to it, and its colour;
    context_on: the goal says the context is on the target ("a chair with a person sitting on it")."""

    target: str
    context: tuple[str, ...]
    colour: str | None = None
    context_on: bool = False

    def pretty(self) -> str:
        """The goal as the reasoning names it ('blue table', 'chest of drawers')."""
        name = self.target.replace("_", " ")
        return f"{self.colour} {name}" if self.colour else name


def parse_goal(goal: str, labels: set[str]) -> GoalSpec:
    """Labels named in a goal text, first one the target ('chair with a person' -> chair, (person,)),
    and the colour it names ('a blue table' -> table, colour blue)."""
    colour = goal_colour(goal)
    text = " " + _ARTICLES.sub(" ", goal.lower()).replace("-", " ") + " "
    context_on = _ON_IT.search(text) is not None
    found: list[tuple[int, str]] = []
    for label in sorted(labels, key=len, reverse=True):
        words = label.replace("_", " ")
        for form in (words + "s", words):
            at = text.find(" " + form + " ")
            if at >= 0 and not any(start <= at < start + len(w) + 2 for start, w in found):
                found.append((at, words))
                break
    found.sort()
    names = [w.replace(" ", "_") for _, w in found]
    if not names:
        return GoalSpec(target=text.strip().replace(" ", "_"), context=(), colour=colour)
    return GoalSpec(target=names[0], context=tuple(names[1:]), colour=colour, context_on=context_on)


def colour_verdict(view: PromptView, object_id: int, colour: str | None) -> str:
    """Whether the prompt shows an object in the goal's colour: 'match', 'other' (another colour
    named for it), or 'unknown' (unclear, or not seen well enough for a word). A goal without a
    colour matches everything."""
    if colour is None:
        return "match"
    word = view.colours.get(object_id)
    if word == colour:
        return "match"
    return "other" if word in NAMED_COLOURS_RGB else "unknown"


@dataclass(frozen=True)
class _Past:
    reached_objects: frozenset[int]
    failed_objects: frozenset[int]
    explored_rooms: frozenset[int]
    failed_rooms: frozenset[int]
    frontiers_exhausted: bool
    just_reached: int | None


def _read_history(lines: tuple[str, ...]) -> _Past:
    """What the history lines say was done. A navigate() that failed is ruled out until the agent
    has moved on (an explored room or a drive to frontiers changes the free space, so it may work
    then), and for good once it failed twice. Frontiers count as used up when find_new_rooms()
    was refused for want of any."""
    reached, explored, failed_rooms = set(), set(), set()
    failures: dict[int, int] = {}
    pending: set[int] = set()
    exhausted = False
    just_reached = None
    for line in lines:
        match = _HISTORY_LINE.match(line)
        if not match:
            continue
        action, argument, outcome = match.groups()
        numbers = re.findall(r"\d+", argument)
        ident = int(numbers[-1]) if numbers else None
        bad = any(w in outcome for w in ("fail", "invalid", "unreachable", "blocked"))
        just_reached = ident if action == "navigate" and not bad else None
        if action == "navigate" and ident is not None:
            if bad:
                failures[ident] = failures.get(ident, 0) + 1
                pending.add(ident)
            else:
                reached.add(ident)
        elif action == "explore" and ident is not None:
            if bad:
                failed_rooms.add(ident)
            else:
                explored.add(ident)
                pending.clear()
        elif action == "find_new_rooms":
            # A drive to frontiers changed the free space, whether it found a room or not; only a
            # refusal (no frontier at all) uses them up, since frontiers appear as the map grows.
            exhausted = bad
            if not bad:
                pending.clear()
    failed_objects = pending | {i for i, n in failures.items() if n >= 2}
    return _Past(frozenset(reached), frozenset(failed_objects), frozenset(explored), frozenset(failed_rooms), exhausted,
                 just_reached)


def room_types(view: PromptView, room_id: int) -> dict[str, float]:
    """How strongly a room's label and objects point to each room type (0..1)."""
    label = view.rooms.get(room_id, "").lower()
    labels = [o.label for o in view.in_room(room_id)]
    scores: dict[str, float] = {}
    for room_type, cues in ROOM_CUES.items():
        hits = sum(1 for name in labels if name in cues)
        score = min(1.0, 0.6 * hits)
        if room_type in label:
            score = 1.0
        scores[room_type] = score
    return scores


def room_score(view: PromptView, room_id: int, goal: GoalSpec) -> float:
    """How likely a room holds the goal: its type against the goal's usual rooms."""
    likely = GOAL_ROOMS.get(goal.target, ())
    types = room_types(view, room_id)
    score = max((types[t] * (1.0 - 0.25 * rank) for rank, t in enumerate(likely) if t in types), default=0.0)
    labels = {o.label for o in view.in_room(room_id)}
    return score + 0.3 * sum(1 for c in goal.context if c in labels)


class TeacherBackend:
    """The scripted teacher as a decider backend."""

    name = "teacher"

    def __init__(self, config: TeacherConfig = TeacherConfig(), labels: set[str] | None = None) -> None:
        from localnav_ros.vocab import load_labelspace

        self._config = config
        self._labels = set(labels) if labels is not None else set(load_labelspace().names.values())

    def decide(self, inp: DecisionInput) -> DecisionResult:
        if inp.check:
            return self._check(inp)
        rng = random.Random(seed_for_request(self._config.seed, inp.request_id or inp.text[-64:]))
        pick = rng.choice if self._config.varied_wording else _first
        view = read_prompt(inp.text)
        goal = parse_goal(view.goal, self._labels | {o.label for o in view.objects.values()})
        history, reasoning, action = self._choose(view, goal, inp, pick)
        openers = [_goal_lookup(view, goal)] if self._config.list_goal_objects else []
        if self._config.quote_last_action:
            openers.append(f"Last action: {view.history[-1] if view.history else 'none'}.")
        reasoning = " ".join([*openers, reasoning])
        text = f"<HISTORY>{history}</HISTORY>\n<REASONING>{reasoning}</REASONING>\n<ACTION>{action}</ACTION>"
        return result_from_text(text, inp, self.name, generated_tokens=len(text.split()))

    def _check(self, inp: DecisionInput) -> DecisionResult:
        view = read_check(inp.text)
        goal = parse_goal(view.goal, self._labels | {view.label})
        # Something on the target touches it; one a few tenths of a metre away is on another object.
        reach = self._config.on_radius_m if goal.context_on else math.inf
        near = {label for label, d in view.near if d is None or d <= reach}
        fits = (view.label == goal.target and all(c in near for c in goal.context)
                and (goal.colour is None or view.colour == goal.colour or view.colour not in NAMED_COLOURS_RGB))
        return result_from_text("yes" if fits else "no", inp, self.name, generated_tokens=1)

    def _choose(self, view: PromptView, goal: GoalSpec, inp: DecisionInput, pick: _Pick) -> tuple[str, str, str]:
        past = _read_history(view.history)
        said = _summary(view, past, pick)
        pretty = goal.pretty()

        def matches(object_id: int) -> bool:
            listed = view.objects.get(object_id)
            return listed is not None and listed.label == goal.target

        def context_met(object_id: int) -> bool:
            near_labels = {view.objects[i].label for i in view.nearby_ids if i in view.objects and i != object_id}
            return all(c in near_labels for c in goal.context)

        def verdict(object_id: int) -> str:
            return colour_verdict(view, object_id, goal.colour)

        # Done only right after navigate() reached it: "within 1 m" in the graph is an estimate, and
        # a spot on its rim can lie outside the real success zone; navigate() walks right up to it.
        # An object reached earlier was checked then and not taken, so it is ruled out now, as is
        # one navigate() failed to reach (the decision rules: do not repeat an action that failed).
        earlier = past.reached_objects - {past.just_reached}
        ruled_out = earlier | past.failed_objects
        here = [i for i in sorted(view.nearby_ids | past.reached_objects) if matches(i) and i not in ruled_out]
        fitting = sorted((i for i in here if context_met(i) and verdict(i) != "other"),
                         key=lambda i: verdict(i) != "match")
        elsewhere = [i for i in view.objects
                     if matches(i) and verdict(i) == "match" and i not in ruled_out]
        # Right next to it, an unclear colour is as close a look as there will be: take it unless
        # another candidate is seen in the goal's colour.
        if past.just_reached in fitting and (verdict(past.just_reached) == "match" or not elsewhere):
            return said, pick(_DONE).format(goal=pretty, id=past.just_reached), "done()"
        # Not taken on arrival: it is ruled out like those reached before.
        checked = earlier | ({past.just_reached} if past.just_reached is not None else set())
        fitting = [i for i in fitting if i not in checked]
        if fitting:
            which = fitting[0]
            wording = _APPROACH if verdict(which) == "match" else _CHECK_COLOUR
            return said, pick(wording).format(goal=pretty, id=which), f"navigate({which})"
        # A matching object in reach that lacks the goal's context, or shows another colour, is
        # ruled out.
        seen = past.reached_objects | set(here)
        rejected = past.failed_objects | checked | {i for i in seen if matches(i) and not context_met(i)}
        rejected |= {i for i in view.objects if matches(i) and verdict(i) == "other"}
        candidates = [o for o in view.objects.values() if o.label == goal.target and o.id not in rejected]
        candidates = [o for o in candidates if o.id in inp.valid_object_ids or not inp.valid_object_ids]
        if candidates:
            def rank(o):  # seen in the goal's colour, the goal's context nearby, the current room, by id
                context_room = sum(1 for c in goal.context if c in {x.label for x in view.in_room(o.room_id)})
                return (verdict(o.id) != "match", -context_room, o.room_id != view.current_room_id, o.id)

            best = min(candidates, key=rank)
            wording = _NAVIGATE if verdict(best.id) == "match" else _CHECK_COLOUR
            return said, pick(wording).format(goal=pretty, id=best.id), f"navigate({best.id})"
        valid_rooms = [r for r in view.rooms if (r in inp.valid_room_ids or not inp.valid_room_ids)]
        unexplored = [r for r in valid_rooms if r not in past.explored_rooms | past.failed_rooms]
        # A listed goal that could not be reached: go into its room first, then try again.
        blocked_rooms = sorted({o.room_id for o in view.objects.values()
                                if o.label == goal.target and o.id in past.failed_objects and o.room_id in unexplored})
        if blocked_rooms:
            room = blocked_rooms[0]
            return said, pick(_EXPLORE_BLOCKED).format(goal=pretty, room=room), f"explore(R({room}))"
        scored = sorted(unexplored, key=lambda r: (-room_score(view, r, goal), r != view.current_room_id, r))
        # A goal without a usual room (a lamp, a picture) may be in any room: search the known ones first.
        anywhere = goal.target not in GOAL_ROOMS
        if scored and (room_score(view, scored[0], goal) >= self._config.promising_score or past.frontiers_exhausted
                       or anywhere):
            room = scored[0]
            return said, pick(_EXPLORE).format(goal=pretty, room=room), f"explore(R({room}))"
        if view.current_room_id is not None and view.current_room_id in unexplored:
            room = view.current_room_id
            return said, pick(_LOOK_HERE).format(goal=pretty, room=room), f"explore(R({room}))"
        if not past.frontiers_exhausted:
            return said, pick(_NEW_ROOMS).format(goal=pretty), "find_new_rooms()"
        return said, pick(_GIVE_UP).format(goal=pretty), "done()"


def _first(options: Sequence[str]) -> str:
    return options[0]


def _goal_lookup(view: PromptView, goal: GoalSpec) -> str:
    """The listed objects with the goal's label, in the prompt's own spelling ('sofa_O(5)')."""
    listed = [f"{o.label}_O({o.id})" for o in sorted(view.objects.values(), key=lambda o: o.id) if o.label == goal.target]
    return f"Goal in the graph: {', '.join(listed) or 'none'}."


def _summary(view: PromptView, past: _Past, pick: _Pick) -> str:
    if not view.history:
        return pick(("Just started.", "No actions yet.", "Starting the search."))
    parts = []
    if past.explored_rooms:
        parts.append("explored " + ", ".join(f"R({r})" for r in sorted(past.explored_rooms)))
    if past.reached_objects:
        parts.append("visited " + ", ".join(f"O({o})" for o in sorted(past.reached_objects)))
    if past.frontiers_exhausted:
        parts.append("no frontier left")
    return ("So far: " + "; ".join(parts) + ".") if parts else f"Last: {view.history[-1]}."


_DONE = (
    "The {goal} O({id}) is within reach and matches the goal, so the search is over.",
    "I am next to {goal} O({id}); it fits the description. Done.",
    "Goal reached: {goal} O({id}) is within 1 m.",
)
_APPROACH = (
    "The {goal} O({id}) is close and fits the goal; stepping right up to it before stopping.",
    "O({id}) is the {goal} I want and it is near; I go next to it.",
)
_CHECK_COLOUR = (
    "O({id}) may be the {goal}: its label fits, but I have not seen its colour clearly; I go and look.",
    "The colour of O({id}) is not clear yet; going to it to check whether it is the {goal}.",
)
_NAVIGATE = (
    "The scene graph lists {goal} O({id}); going to it.",
    "A {goal} is in the graph as O({id}), so I navigate there.",
    "O({id}) is a {goal}, the object I am looking for.",
)
_EXPLORE = (
    "No {goal} listed yet; R({room}) is the room most likely to hold one, so I explore it.",
    "R({room}) looks like the kind of room with a {goal}; exploring it.",
    "The objects in R({room}) suggest a {goal} may be there; I will look around it.",
)
_EXPLORE_BLOCKED = (
    "The {goal} could not be reached from here; I explore its room R({room}) to get closer.",
    "No way to the {goal} yet; going into R({room}) first, then I try again.",
)
_LOOK_HERE = (
    "No {goal} seen yet and no room looks promising; I look around R({room}) first.",
    "Nothing points to a {goal} yet, so I start by looking around my room R({room}).",
)
_NEW_ROOMS = (
    "No known room is likely to hold a {goal}; searching for new rooms.",
    "The explored rooms do not fit a {goal}; I go to the frontier to find more rooms.",
    "Still no {goal} and no promising room; discovering new rooms.",
)
_GIVE_UP = (
    "Every room is explored and no frontier is left; the {goal} cannot be found.",
    "Nothing left to explore and no {goal} found; stopping.",
)
