"""Read back what a composed prompt shows: goal, location, nearby objects, rooms, history.

The scripted teacher decides from the prompt text alone, as a cloud model would, so it must read
the composer's sections: `OBJECTIVE ... closest: <goal>`, `Current Location: R(n)|Unknown`,
`Objects within 1.0 m: label_O(id), ...`, the `ROOMS (Scene Graph):` block of
`R(n)[ (label)]: label_O(id), ...` lines and `Unassigned objects: ...`, and the
`PREVIOUS ACTIONS` lines. A colour goal's candidates carry the colour word the composer read from
the images after their name (`table_O(12) (red)`, `table_O(15) (colour unclear)`). Every prompt
style (normal, caveman, no-CoT) keeps these markers. A target check's question
(prompting.check) is read by read_check: `TARGET: label_O(id) [(colour)] ...` and
`Objects within 1.0 m of it: label_O(id) at 0.3 m, ...`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

_OBJECT = re.compile(r"([A-Za-z][A-Za-z0-9_]*)_O\((\d+)\)")
_ROOM_LINE = re.compile(r"^R\((\d+)\)(?:\s*\(([^)]*)\))?:\s*(.*)$")
_GOAL = re.compile(r"^OBJECTIVE:.*?closest:\s*(.+?)\s*$", re.MULTILINE)
_LOCATION = re.compile(r"^Current Location:\s*(?:R\((\d+)\)|.*)$", re.MULTILINE)
_NEARBY = re.compile(r"^Objects within [\d.]+ m:\s*(.*)$", re.MULTILINE)
_HEADER = re.compile(r"^([A-Z][A-Z ]+[A-Z])(?: \(.*\))?:")
_OBJECT_COLOUR = re.compile(r"[A-Za-z][A-Za-z0-9_]*_O\((\d+)\) \(([^)]*)\)")
_TARGET = re.compile(r"^TARGET:\s*([A-Za-z][A-Za-z0-9_]*)_O\(\d+\)(?: \(([^)]*)\))?", re.MULTILINE)
_NEAR_IT = re.compile(r"^Objects within [\d.]+ m of it:\s*(.*)$", re.MULTILINE)
_NEAR_ENTRY = re.compile(r"([A-Za-z][A-Za-z0-9_]*)_O\(\d+\)(?: at ([\d.]+) m)?")


@dataclass(frozen=True)
class ListedObject:
    """An object as the prompt lists it."""

    id: int
    label: str
    room_id: int | None


@dataclass(frozen=True)
class PromptView:
    """The facts a prompt states, in plain fields."""

    goal: str
    current_room_id: int | None
    nearby_ids: frozenset[int]
    objects: dict[int, ListedObject] = field(default_factory=dict)
    rooms: dict[int, str] = field(default_factory=dict)
    history: tuple[str, ...] = ()
    colours: dict[int, str] = field(default_factory=dict)

    def in_room(self, room_id: int | None) -> list[ListedObject]:
        return [o for o in self.objects.values() if o.room_id == room_id]


def _sections(text: str) -> dict[str, list[str]]:
    """Lines under each upper-case section header ('ROOMS', 'PREVIOUS ACTIONS', ...)."""
    sections: dict[str, list[str]] = {"": []}
    current = ""
    for line in text.splitlines():
        header = _HEADER.match(line)
        if header:
            current = header.group(1)
            sections.setdefault(current, [])
            continue
        sections[current].append(line.strip())
    return sections


def read_prompt(text: str) -> PromptView:
    """The PromptView of a composed prompt; missing sections read as empty."""
    goal_match = _GOAL.search(text)
    location = _LOCATION.search(text)
    nearby = _NEARBY.search(text)
    sections = _sections(text)
    objects: dict[int, ListedObject] = {}
    rooms: dict[int, str] = {}
    for line in sections.get("ROOMS", []):
        room = _ROOM_LINE.match(line)
        if room:
            room_id: int | None = int(room.group(1))
            rooms[int(room.group(1))] = (room.group(2) or "").strip()
            listed = room.group(3)
        elif line.startswith("Unassigned"):
            room_id, listed = None, line
        else:
            continue
        for label, object_id in _OBJECT.findall(listed):
            objects[int(object_id)] = ListedObject(int(object_id), label, room_id)
    history = tuple(line[2:] for line in sections.get("PREVIOUS ACTIONS", []) if line.startswith("- "))
    return PromptView(
        goal=goal_match.group(1) if goal_match else "",
        current_room_id=int(location.group(1)) if location and location.group(1) else None,
        nearby_ids=frozenset(int(i) for _, i in _OBJECT.findall(nearby.group(1))) if nearby else frozenset(),
        objects=objects,
        rooms=rooms,
        history=history,
        colours={int(i): colour.strip() for i, colour in _OBJECT_COLOUR.findall(text)},
    )


@dataclass(frozen=True)
class CheckView:
    """The facts a target check's question states: the goal, the object, its colour, its neighbours
    as (label, ground distance in m or None where the question gives none), nearest first."""

    goal: str
    label: str
    colour: str | None
    near: tuple[tuple[str, float | None], ...]


def read_check(text: str) -> CheckView:
    """The CheckView of a target check's question; missing lines read as empty."""
    goal_match = _GOAL.search(text)
    target = _TARGET.search(text)
    near = _NEAR_IT.search(text)
    return CheckView(
        goal=goal_match.group(1) if goal_match else "",
        label=target.group(1) if target else "",
        colour=target.group(2).strip() if target and target.group(2) else None,
        near=tuple((label, float(d) if d else None) for label, d in _NEAR_ENTRY.findall(near.group(1))) if near else (),
    )
