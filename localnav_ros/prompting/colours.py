"""Colour words for scene-graph objects, read from the camera pixels that fall inside their boxes.

A goal such as "a blue table" is only reachable if the prompt says which table looks blue, so the
composer names the colour of the goal's candidates from the images the decider also gets. Hue
thresholds fail under shading: a shaded white sofa is as dark as a lit grey one, and dark orange
has the hue of brown. Shading, though, scales a surface's RGB (Lambertian light times albedo), so
a pixel of a named colour lies near the segment {gain * rgb: min_gain <= gain <= max_gain}; each
pixel votes for the colour whose segment is nearest (white and grey differ in their slight tint,
brown and orange in blue against red, both kept by scaling). Pixels near no segment (floor,
walls, other objects inside the box) do not vote, and the colour is named only when enough
pixels agree; otherwise it is UNSURE, which a decider treats as "possible, look closer".
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from localnav_ros.prompting.marks import CameraFrame
from localnav_ros.scene_graph.types import ObjectNode
from localnav_ros.vocab import NAMED_COLOURS_RGB

UNSURE = "unsure"


@dataclass(frozen=True)
class ColourConfig:
    """How colours are named.

    Attributes:
        min_gain: darkest shading times albedo tint (the simulator's renderer: ambient 0.45 times
            tint 0.85 = 0.38, less a little slack).
        max_gain: brightest (full light times tint 1.15, plus a little slack).
        max_residual: a pixel further than this (RGB units) from every colour's segment is no colour.
        min_margin: a pixel votes only if its best colour is this much nearer than the second best.
        min_pixels: fewer voting pixels than this give UNSURE.
        min_share: the winning colour needs this share of the voting pixels, else UNSURE.
        box_pad_m: the box grows by this much per side, because the visible surfaces lie on it
            and depth noise puts their points just outside as often as inside.
        bottom_lift_m: points this little above the box's bottom do not count (at most a quarter of
            its height): there the floor or the table it stands on shows.
    """

    min_gain: float = 0.35
    max_gain: float = 1.2
    max_residual: float = 12.0
    min_margin: float = 1.5
    min_pixels: int = 20
    min_share: float = 0.7
    box_pad_m: float = 0.03
    bottom_lift_m: float = 0.05


_NAMES = tuple(NAMED_COLOURS_RGB)
_PALETTE = np.array([NAMED_COLOURS_RGB[n] for n in _NAMES], dtype=float)


def pixel_votes(pixels_rgb: np.ndarray, config: ColourConfig) -> np.ndarray:
    """Index into NAMED_COLOURS_RGB voted by each pixel (N, 3), or -1 for no clear colour.

    The distance to a colour is the one to its shaded segment, clipped to what uint8 can hold.
    """
    p = np.asarray(pixels_rgb, dtype=float).reshape(-1, 3)
    gain = np.clip(p @ _PALETTE.T / np.sum(_PALETTE**2, axis=1), config.min_gain, config.max_gain)
    nearest = np.clip(gain[:, :, None] * _PALETTE[None, :, :], 0.0, 255.0)
    residual = np.linalg.norm(p[:, None, :] - nearest, axis=2)
    order = np.argsort(residual, axis=1)
    best = residual[np.arange(len(p)), order[:, 0]]
    second = residual[np.arange(len(p)), order[:, 1]]
    clear = (best <= config.max_residual) & (second - best >= config.min_margin)
    return np.where(clear, order[:, 0], -1)


def vote_counts(pixels_rgb: np.ndarray, config: ColourConfig) -> np.ndarray:
    """Votes per colour of NAMED_COLOURS_RGB for pixels (N, 3), then the pixels that gave none (len + 1,).

    Counts add up, so the evidence of several frames is their sum.
    """
    votes = pixel_votes(pixels_rgb, config)
    return np.bincount(np.where(votes >= 0, votes, len(_NAMES)), minlength=len(_NAMES) + 1)


def name_from_counts(counts: np.ndarray, config: ColourConfig = ColourConfig()) -> str:
    """The colour word the votes (vote_counts) agree on, or UNSURE when too few vote or they disagree."""
    votes = counts[: len(_NAMES)]
    total = int(votes.sum())
    if total < config.min_pixels:
        return UNSURE
    winner = int(np.argmax(votes))
    return _NAMES[winner] if votes[winner] >= config.min_share * total else UNSURE


def name_colour(pixels_rgb: np.ndarray, config: ColourConfig = ColourConfig()) -> str:
    """The colour word most pixels (N, 3) agree on, or UNSURE."""
    return name_from_counts(vote_counts(pixels_rgb, config), config)


def _points_map(frame: CameraFrame) -> tuple[np.ndarray, np.ndarray]:
    """Map-frame points (N, 3) of the frame's valid depth pixels and the rgb pixel (N, 3) each one sees."""
    depth = np.asarray(frame.depth_m, dtype=float)
    hd, wd = depth.shape
    h, w = frame.rgb.shape[:2]
    rows_d, cols_d = np.nonzero(np.isfinite(depth) & (depth > 0))
    z = depth[rows_d, cols_d]
    # Depth pixel centres in the rgb image's pixels (depth may have its own resolution).
    u = (cols_d + 0.5) * w / wd - 0.5
    v = (rows_d + 0.5) * h / hd - 0.5
    K = np.asarray(frame.K, dtype=float)
    optical = np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], axis=1)
    T = np.asarray(frame.T_map_optical, dtype=float)
    points = optical @ T[:3, :3].T + T[:3, 3]
    rows = np.clip(np.rint(v).astype(int), 0, h - 1)
    cols = np.clip(np.rint(u).astype(int), 0, w - 1)
    return points, frame.rgb[rows, cols]


def _inside(points_m: np.ndarray, obj: ObjectNode, config: ColourConfig) -> np.ndarray:
    """Which points lie in the object's box, grown by box_pad_m but cut above its bottom."""
    lo, hi = np.asarray(obj.bbox_min_m, dtype=float), np.asarray(obj.bbox_max_m, dtype=float)
    low = lo - config.box_pad_m
    low[2] = lo[2] + min(config.bottom_lift_m, 0.25 * (hi[2] - lo[2]))
    return np.all((points_m >= low) & (points_m <= hi + config.box_pad_m), axis=1)


def object_votes(
    objects: Iterable[ObjectNode], frames: Sequence[CameraFrame], config: ColourConfig = ColourConfig()
) -> dict[int, np.ndarray]:
    """The vote_counts of each object over the pixels of all frames (with depth) inside its box.

    Any pixel of the box counts, marked or not: right in front of an object its centre may lie
    below the image, yet its surface fills the view.
    """
    objs = list(objects)
    counts = {o.id: np.zeros(len(_NAMES) + 1, dtype=np.int64) for o in objs}
    for frame in frames:
        if frame.depth_m is None:
            continue
        points, rgb = _points_map(frame)
        for obj in objs:
            counts[obj.id] += vote_counts(rgb[_inside(points, obj, config)], config)
    return counts


def goal_colour(goal: str) -> str | None:
    """The colour word a goal text names ("a blue table" -> "blue"), or None."""
    words = set(goal.lower().replace(",", " ").split())
    return next((name for name in _NAMES if name in words or (name == "grey" and "gray" in words)), None)
