"""What a room of each type holds, how big things are, and which colours they come in.

Plain tables, not logic: a room type lists (label, probability, min count, max count, placement);
placements are 'wall' (back against a wall), 'corner', 'center', 'mount' (hung on a wall at a
height), 'on' (on top of a supporting object) and 'dining' (a table with chairs around it). Labels
are names in config/label_spaces/localnav_mpcat40.yaml.
"""

from __future__ import annotations

from dataclasses import dataclass

from localnav_ros.vocab import NAMED_COLOURS_RGB


@dataclass(frozen=True)
class Prior:
    """One kind of object a room type may hold."""

    label: str
    probability: float
    min_count: int
    max_count: int
    placement: str
    support: str = ""  # the label an 'on' object stands on


ROOM_PRIORS: dict[str, tuple[Prior, ...]] = {
    "living_room": (
        Prior("sofa", 1.0, 1, 2, "wall"),
        Prior("table", 0.8, 1, 1, "center"),
        Prior("tv_monitor", 0.8, 1, 1, "mount"),
        Prior("chair", 0.5, 1, 2, "wall"),
        Prior("piano", 0.35, 1, 1, "wall"),
        Prior("fireplace", 0.3, 1, 1, "wall"),
        Prior("bookshelf", 0.4, 1, 1, "wall"),
        Prior("plant", 0.6, 1, 2, "corner"),
        Prior("lighting", 0.4, 1, 1, "corner"),
        Prior("picture", 0.6, 1, 2, "mount"),
        Prior("air_conditioner", 0.3, 1, 1, "mount"),
        Prior("vase", 0.4, 1, 1, "on", "table"),
    ),
    "kitchen": (
        Prior("counter", 1.0, 1, 1, "wall"),
        Prior("refrigerator", 1.0, 1, 1, "wall"),
        Prior("oven", 0.8, 1, 1, "wall"),
        Prior("sink", 0.9, 1, 1, "wall"),
        Prior("microwave", 0.6, 1, 1, "on", "counter"),
        Prior("table", 0.6, 1, 1, "dining"),
        Prior("stool", 0.3, 1, 2, "corner"),
    ),
    "dining_room": (
        Prior("table", 1.0, 1, 1, "dining"),
        Prior("cabinet", 0.5, 1, 1, "wall"),
        Prior("picture", 0.6, 1, 2, "mount"),
        Prior("plant", 0.5, 1, 1, "corner"),
        Prior("vase", 0.4, 1, 1, "on", "table"),
    ),
    "bedroom": (
        Prior("bed", 1.0, 1, 1, "wall"),
        Prior("chest_of_drawers", 0.7, 1, 1, "wall"),
        Prior("cabinet", 0.5, 1, 1, "wall"),
        Prior("chair", 0.3, 1, 1, "wall"),
        Prior("picture", 0.5, 1, 1, "mount"),
        Prior("lighting", 0.4, 1, 1, "corner"),
        Prior("clothes", 0.3, 1, 1, "corner"),
        Prior("tv_monitor", 0.2, 1, 1, "mount"),
    ),
    "bathroom": (
        Prior("toilet", 1.0, 1, 1, "wall"),
        Prior("sink", 1.0, 1, 1, "wall"),
        Prior("bathtub", 0.7, 1, 1, "wall"),
        Prior("shower", 0.4, 1, 1, "corner"),
        Prior("mirror", 0.8, 1, 1, "mount"),
        Prior("towel", 0.6, 1, 2, "mount"),
    ),
    "office": (
        Prior("table", 1.0, 1, 1, "wall"),
        Prior("chair", 1.0, 1, 1, "center"),
        Prior("laptop", 0.7, 1, 1, "on", "table"),
        Prior("bookshelf", 0.7, 1, 1, "wall"),
        Prior("shelving", 0.4, 1, 1, "wall"),
        Prior("plant", 0.4, 1, 1, "corner"),
        Prior("gym_equipment", 0.2, 1, 1, "corner"),
    ),
    "hallway": (
        Prior("cabinet", 0.3, 1, 1, "wall"),
        Prior("picture", 0.5, 1, 2, "mount"),
        Prior("plant", 0.4, 1, 1, "corner"),
        Prior("shelving", 0.3, 1, 1, "wall"),
        Prior("mirror", 0.3, 1, 1, "mount"),
    ),
}

# (width along the wall, depth away from it, height) in metres; 'mount' objects add their height
# above the floor as a fourth value.
SIZES_M: dict[str, tuple[float, ...]] = {
    "sofa": (2.0, 0.9, 0.85),
    "table": (1.4, 0.9, 0.75),
    "tv_monitor": (1.1, 0.08, 0.65, 1.0),
    "chair": (0.5, 0.5, 0.9),
    "piano": (1.5, 0.6, 1.2),
    "fireplace": (1.4, 0.5, 1.1),
    "bookshelf": (1.0, 0.35, 1.9),
    "plant": (0.45, 0.45, 1.1),
    "lighting": (0.4, 0.4, 1.6),
    "picture": (0.8, 0.04, 0.6, 1.3),
    "air_conditioner": (0.9, 0.25, 0.3, 2.0),
    "vase": (0.2, 0.2, 0.35),
    "counter": (2.4, 0.6, 0.9),
    "refrigerator": (0.7, 0.7, 1.8),
    "oven": (0.6, 0.6, 0.9),
    "sink": (0.6, 0.5, 0.9),
    "microwave": (0.5, 0.35, 0.3),
    "stool": (0.4, 0.4, 0.65),
    "cabinet": (1.0, 0.5, 1.9),
    "bed": (1.6, 2.0, 0.55),
    "chest_of_drawers": (1.0, 0.5, 0.9),
    "clothes": (0.6, 0.4, 1.2),
    "toilet": (0.4, 0.65, 0.8),
    "bathtub": (1.7, 0.75, 0.6),
    "shower": (0.9, 0.9, 2.1),
    "mirror": (0.6, 0.03, 0.8, 1.2),
    "towel": (0.5, 0.05, 0.7, 0.9),
    "laptop": (0.35, 0.25, 0.03),
    "shelving": (1.2, 0.4, 1.8),
    "gym_equipment": (0.8, 1.6, 1.2),
    "person": (0.45, 0.35, 1.7),
}

# Labels that carry a colour attribute, and the colours a renderer draws them with (RGB 0-255).
COLOURED_LABELS = frozenset(
    {"sofa", "chair", "bed", "table", "cabinet", "chest_of_drawers", "stool", "towel", "vase", "clothes", "refrigerator"}
)
# The simulator paints in the colour words the composer names (one table for both).
COLOURS_RGB = NAMED_COLOURS_RGB

# Attribute phrases used by goals; a home holds at most one sitting person, so each is unique.
ATTR_PERSON_ON_CHAIR = "person sitting on it"
ATTR_SITTING_ON_CHAIR = "sitting on a chair"
ATTR_AT_TABLE = "sitting at a table"
ATTR_STANDING = "standing"
