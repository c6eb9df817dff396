"""The project's shared words: the action space, label spaces, colour names and the state enums.

Every stage speaks these, so they live below all of them. The enums mirror constants of the
.msg contract (localnav_msgs NavStatus, PoseCommand, PlannerStatus); a test compares them with
msg_schemas/. Label spaces use Hydra's YAML layout: category index <-> name, and which labels
are objects.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path

import yaml

from localnav_ros.paths import CONFIG_DIR

ACTIONS: tuple[str, ...] = ("navigate", "explore", "find_new_rooms", "done")
"""The paper's action space, in the spelling the Decision message carries."""
ARGUMENT_FREE_ACTIONS: tuple[str, ...] = ("find_new_rooms", "done")
"""The actions written without an id: find_new_rooms(), done()."""
CHECK_ANSWERS: tuple[str, ...] = ("yes", "no")
"""The answers to a target check (is the object done() stops at the goal?), as the Decision carries them."""

DEFAULT_LABELSPACE = CONFIG_DIR / "label_spaces" / "localnav_mpcat40.yaml"
"""The simulator's and the builder's label space (mpcat40 with LocalNav's object labels)."""

# Reference albedos (RGB 0-255) of the colour words: the composer names colours by them and the
# simulator paints its objects with them (localnav_ros.sim.priors.COLOURS_RGB).
NAMED_COLOURS_RGB: dict[str, tuple[int, int, int]] = {
    "red": (200, 40, 40),
    "blue": (40, 70, 200),
    "green": (50, 160, 60),
    "yellow": (230, 200, 40),
    "white": (235, 235, 230),
    "black": (35, 35, 35),
    "brown": (120, 75, 40),
    "grey": (130, 130, 135),
    "orange": (235, 130, 30),
    "purple": (120, 50, 150),
}


class NavState(enum.IntEnum):
    """The navigator's state; values match localnav_msgs/msg/NavStatus constants."""

    IDLE = 0
    DECIDING = 1
    MOVING = 2
    LOOKING_AROUND = 3
    SUCCEEDED = 4
    FAILED = 5


class OperatorCommand(enum.IntEnum):
    """Handheld instructions; values match localnav_msgs/msg/PoseCommand constants."""

    STOP = 0
    WALK_TO = 1
    TURN_TO = 2
    LOOK_AROUND = 3


class PlannerState(enum.IntEnum):
    """Planner progress; values match localnav_msgs/msg/PlannerStatus constants."""

    IDLE = 0
    MOVING = 1
    REACHED = 2
    BLOCKED = 3
    STALE = 4


@dataclass(frozen=True)
class LabelSpace:
    """Names of semantic labels and the subset that become object nodes."""

    names: dict[int, str]
    object_labels: frozenset[int]
    invalid_labels: frozenset[int] = frozenset()

    def name(self, label: int) -> str:
        """Name of a label, or 'label_<n>' for one the file does not name."""
        return self.names.get(label, f"label_{label}")

    def index(self, name: str) -> int:
        """Label index of a name; raises KeyError naming the label space's size."""
        for label, label_name in self.names.items():
            if label_name == name:
                return label
        raise KeyError(f"label {name!r} is not in this label space of {len(self.names)} labels")


def load_labelspace(path: Path | str = DEFAULT_LABELSPACE) -> LabelSpace:
    """Read a Hydra label-space YAML file (label_names, object_labels)."""
    data = yaml.safe_load(Path(path).read_text())
    names = {int(entry["label"]): str(entry["name"]) for entry in data.get("label_names", [])}
    objects = frozenset(int(v) for v in data.get("object_labels", names))
    invalid = frozenset(int(v) for v in data.get("invalid_labels", []))
    return LabelSpace(names=names, object_labels=objects, invalid_labels=invalid)
