"""Every sentence the VLM reads, in one place, for each prompt style.

The paper's appendix figure fixes the sections (ROLE, OBJECTIVE, current state, ROOMS, LOOKAROUND
PANORAMA, AVAILABLE ACTIONS, DECISION RULES, response format). Keeping the words here, apart from
the code that fills them in, lets the ablation styles be derived instead of copy-pasted: caveman is
the normal wording with articles and filler dropped, no-CoT the normal wording without the
REASONING section.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields, replace
from enum import Enum

from localnav_ros.prompting.errors import PromptError


class PromptStyle(str, Enum):
    """Prompt styles: the paper's prompt and its two ablations."""

    NORMAL = "normal"
    CAVEMAN = "caveman"
    NO_COT = "no_cot"


def parse_style(name: str) -> PromptStyle:
    """Style of a parameter value ('normal', 'caveman', 'no_cot'); raises PromptError otherwise."""
    try:
        return PromptStyle(name)
    except ValueError:
        valid = ", ".join(s.value for s in PromptStyle)
        raise PromptError(f"prompt style {name!r} is unknown; use one of {valid}") from None


@dataclass(frozen=True)
class Wording:
    """The fixed text of one prompt style; placeholders in braces are filled by prompt_text."""

    role: str
    objective: str
    state_header: str
    location: str
    location_unknown: str
    nearby: str
    none_word: str
    history_header: str
    history_empty: str
    rooms_header: str
    room_line: str
    room_empty: str
    room_more: str
    unassigned: str
    omitted: str
    camera: str
    panorama: str
    image_ordinals: tuple[str, str]
    panorama_where: str
    actions_header: str
    actions: tuple[str, ...]
    rules_header: str
    rules: tuple[str, ...]
    format_header: str
    format_lines: tuple[str, ...]
    object_colour: str
    colour_unsure: str


NORMAL_WORDING = Wording(
    role=(
        "ROLE: You are the navigation brain of a robot that finds objects in a building. "
        "You get a 3D scene graph of the rooms and objects seen so far, and you choose the next "
        "high-level action."
    ),
    objective="OBJECTIVE: Find and navigate to the closest: {goal}",
    state_header="CURRENT STATE:",
    location="Current Location: {room}",
    location_unknown="Unknown",
    nearby="Objects within {radius_m:.1f} m: {objects}",
    none_word="none",
    history_header="PREVIOUS ACTIONS (oldest first):",
    history_empty="PREVIOUS ACTIONS: none yet",
    rooms_header="ROOMS (Scene Graph):",
    room_line="{room}: {objects}",
    room_empty="no objects seen yet",
    room_more="(+{count} more not shown)",
    unassigned="Unassigned objects: {objects}",
    omitted=(
        "{count} objects are left out to fit the prompt; the nearest ones and the ones that "
        "match the goal are shown."
    ),
    camera=(
        "CAMERA IMAGE: The first image is your current view. Each number drawn on it is the id "
        "of a scene-graph object, coloured by room. Marked ids: {ids}."
    ),
    panorama=(
        "LOOKAROUND PANORAMA: The {which} image is a 360 degree panorama from your last "
        "look-around{where}: {views} views from left to right, turning clockwise from your "
        "heading at the start. Object ids are marked on it in the same way. Marked ids: {ids}."
    ),
    image_ordinals=("first", "second"),
    panorama_where=" in {room}",
    actions_header="AVAILABLE ACTIONS:",
    actions=(
        "- navigate(object_id): go to a listed object, e.g. navigate(3). Use it when the goal "
        "object is listed.",
        "- explore(room_id): go into a room and look around it, e.g. explore(R(1)). Use it to "
        "search a known room that may hold the goal.",
        "- find_new_rooms(): go to the edge of the explored area to discover rooms that are "
        "not in the scene graph yet.",
        "- done(): stop. Use it only when the goal object is within {radius_m:.1f} m.",
    ),
    rules_header="DECISION RULES:",
    rules=(
        "- Valid room ids: {room_ids}. Use only these and the object ids listed above.",
        "- Choose exactly one action.",
        "- Do not repeat an action that failed.",
        "- If the goal object is listed, navigate to it instead of exploring.",
        "- If no known room is likely to hold the goal, use find_new_rooms().",
    ),
    format_header="RESPONSE FORMAT (reply with exactly these tags):",
    format_lines=(
        "<HISTORY>one short line on what you did so far</HISTORY>",
        "<REASONING>a short reason for the next action</REASONING>",
        "<ACTION>one action, e.g. navigate(3)</ACTION>",
    ),
    object_colour="{object} ({colour})",
    colour_unsure="colour unclear",
)

# Articles, copulas and filler: the words the caveman ablation drops.
CAVEMAN_DROPPED = frozenset(
    "a an the is are be please just simply really very also then that which of".split()
)
# Placeholders and tags must survive the caveman rewrite untouched.
_TOKEN = re.compile(r"\{[^}]*\}|<[^>]*>|[A-Za-z]+(?:'[a-z]+)?|[^A-Za-z]")


def _caveman_sentence(text: str) -> str:
    """The sentence with CAVEMAN_DROPPED words (and the space after each) removed."""
    kept: list[str] = []
    dropped_word = False
    for token in _TOKEN.findall(text):
        if token.lower() in CAVEMAN_DROPPED:
            dropped_word = True
            continue
        if not (dropped_word and token == " "):
            kept.append(token)
        dropped_word = False
    return "".join(kept)


def caveman_wording(wording: Wording) -> Wording:
    """The same wording with articles and filler dropped from every sentence."""
    changes: dict[str, object] = {}
    for f in fields(wording):
        value = getattr(wording, f.name)
        if isinstance(value, tuple):
            changes[f.name] = tuple(_caveman_sentence(v) for v in value)
        else:
            changes[f.name] = _caveman_sentence(value)
    return replace(wording, **changes)


def no_cot_wording(wording: Wording) -> Wording:
    """The same wording without the REASONING section in the response format."""
    return replace(wording, format_lines=tuple(l for l in wording.format_lines if "<REASONING>" not in l))


WORDINGS: dict[PromptStyle, Wording] = {
    PromptStyle.NORMAL: NORMAL_WORDING,
    PromptStyle.CAVEMAN: caveman_wording(NORMAL_WORDING),
    PromptStyle.NO_COT: no_cot_wording(NORMAL_WORDING),
}
