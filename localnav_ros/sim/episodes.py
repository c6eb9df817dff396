"""ObjectNav episodes: a start pose, a goal text, the objects that satisfy it, view points, geodesic.

An object is reached when the agent stands within the success distance of its footprint (1.0 m
as in the paper's ablations; 0.25 m strict) and, with the view-point check, can see it from
its eye. View points are the reachable grid cells that satisfy both; the episode's geodesic is the
shortest route to the nearest one (the l of SPL). Splits draw homes from disjoint seed ranges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from localnav_ros.grid import GridError, NavGrid
from localnav_ros.sim.agents import BodyPose
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home, SimObject, generate_home
from localnav_ros.sim.priors import ATTR_AT_TABLE, ATTR_PERSON_ON_CHAIR, COLOURS_RGB
from localnav_ros.sim.render import LineOfSight
from localnav_ros.sim.routes import floor_grids, plan_route, route_length_m

SPLIT_HOME_SEEDS = {"train": range(0, 100_000), "val": range(100_000, 101_000), "test": range(101_000, 102_000)}
SUCCESS_DISTANCE_M = 1.0
STRICT_SUCCESS_DISTANCE_M = 0.25
EYE_HEIGHT_M = 1.0
MIN_START_GEODESIC_M = 2.0
XYZ = tuple[float, float, float]


@dataclass(frozen=True)
class GoalSpec:
    """A goal as text and the rule that picks its objects: a label plus attributes they must all have."""

    text: str
    label: str
    attributes: tuple[str, ...] = ()

    def matches(self, obj: SimObject) -> bool:
        """Whether an object satisfies this goal."""
        return obj.label == self.label and all(a in obj.attributes for a in self.attributes)


@dataclass(frozen=True)
class ObjectNavEpisode:
    """One ObjectNav episode; the home is regenerated from (home_seed, two_floors)."""

    episode_id: str
    split: str
    home_seed: int
    two_floors: bool
    start: BodyPose
    goal: GoalSpec
    goal_object_ids: tuple[int, ...]
    view_points_m: tuple[XYZ, ...]
    geodesic_m: float
    success_distance_m: float = SUCCESS_DISTANCE_M

    @property
    def goal_text(self) -> str:
        """The goal as the user says it."""
        return self.goal.text


@dataclass(frozen=True)
class SequentialTask:
    """Several goals in one run: each leg starts where the previous one's shortest route ended."""

    task_id: str
    split: str
    home_seed: int
    two_floors: bool
    start: BodyPose
    legs: tuple[ObjectNavEpisode, ...]


PERSON_ON_CHAIR_GOAL = GoalSpec("chair with a person sitting on it", "chair", (ATTR_PERSON_ON_CHAIR,))
PERSON_AT_TABLE_GOAL = GoalSpec("person sitting at a table", "person", (ATTR_AT_TABLE,))


def goal_for_text(text: str) -> GoalSpec:
    """The GoalSpec of a goal text: the two sitting-person goals, "<colour> <label>", or a label
    (spaces for underscores, e.g. "tv monitor")."""
    for g in (PERSON_ON_CHAIR_GOAL, PERSON_AT_TABLE_GOAL):
        if text == g.text:
            return g
    words = text.split(" ", 1)
    if len(words) == 2 and words[0] in COLOURS_RGB:
        return GoalSpec(text, words[1].replace(" ", "_"), (words[0],))
    return GoalSpec(text, text.replace(" ", "_"))


def goal_specs(home: Home) -> list[GoalSpec]:
    """Every goal a home can answer: each label present, colour + label, the sitting-person goals."""
    labels = sorted({o.label for o in home.objects})
    specs = [GoalSpec(label.replace("_", " "), label) for label in labels]
    for label in labels:
        colours = sorted({a for o in home.objects if o.label == label for a in o.attributes if a in COLOURS_RGB})
        specs += [GoalSpec(f"{c} {label.replace('_', ' ')}", label, (c,)) for c in colours]
    specs += [g for g in (PERSON_ON_CHAIR_GOAL, PERSON_AT_TABLE_GOAL) if any(g.matches(o) for o in home.objects)]
    return specs


def _targets(o: SimObject) -> np.ndarray:
    """Points of an object a line of sight may aim at: its centre, five near its top, four low
    near its corners (a chair's legs stay visible under the person sitting on it)."""
    lo, hi = np.array(o.bbox_min_m), np.array(o.bbox_max_m)
    c = (lo + hi) / 2
    top, low = hi[2] - 0.02, lo[2] + 0.25 * (hi[2] - lo[2])
    pts = [c, (c[0], c[1], top)]
    for fx, fy in ((0.2, 0.5), (0.8, 0.5), (0.5, 0.2), (0.5, 0.8)):
        pts.append((lo[0] + fx * (hi[0] - lo[0]), lo[1] + fy * (hi[1] - lo[1]), top))
    for fx, fy in ((0.1, 0.1), (0.9, 0.1), (0.1, 0.9), (0.9, 0.9)):
        pts.append((lo[0] + fx * (hi[0] - lo[0]), lo[1] + fy * (hi[1] - lo[1]), low))
    return np.array(pts, float)


def _footprint_distance(o: SimObject, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    dx = np.maximum(np.maximum(o.bbox_min_m[0] - x, x - o.bbox_max_m[0]), 0.0)
    dy = np.maximum(np.maximum(o.bbox_min_m[1] - y, y - o.bbox_max_m[1]), 0.0)
    return np.hypot(dx, dy)


def sees(los: LineOfSight, o: SimObject, eyes_m: np.ndarray) -> np.ndarray:
    """Per eye position (N, 3): whether some line of sight meets the object first."""
    eyes = np.asarray(eyes_m, float).reshape(-1, 3)
    targets = _targets(o)
    hits = los.first_instance(np.repeat(eyes, len(targets), axis=0), np.tile(targets, (len(eyes), 1)))
    return (hits.reshape(len(eyes), len(targets)) == o.id).any(axis=1)


def view_points(
    home: Home,
    grids: Sequence[NavGrid],
    los: LineOfSight,
    objects: Sequence[SimObject],
    success_distance_m: float = SUCCESS_DISTANCE_M,
    eye_height_m: float = EYE_HEIGHT_M,
) -> list[XYZ]:
    """Free cells within success distance of an object that see it from eye height (if none sees
    it, those within distance only)."""
    out: list[XYZ] = []
    for o in objects:
        floor = home.room(o.room_id).floor
        g, z = grids[floor], floor * home.floor_height_m
        rows, cols = np.nonzero(g.free)
        x = g.origin_xy_m[0] + (cols + 0.5) * g.resolution_m
        y = g.origin_xy_m[1] + (rows + 0.5) * g.resolution_m
        near = _footprint_distance(o, x, y) <= success_distance_m
        x, y = x[near], y[near]
        if len(x) == 0:
            continue
        seen = sees(los, o, np.stack([x, y, np.full_like(x, z + eye_height_m)], axis=1))
        keep = seen if seen.any() else np.ones_like(seen)
        out += [(float(a), float(b), z) for a, b in zip(x[keep], y[keep])]
    return out


def shortest_route(home: Home, grids: Sequence[NavGrid], start: BodyPose, points_m: Sequence[XYZ]) -> list[XYZ]:
    """Shortest route from a pose to the nearest of some points (on any floors)."""
    start_floor = start.floor(home.floor_height_m)
    best: list[XYZ] | None = None
    for floor in sorted({int(round(p[2] / home.floor_height_m)) for p in points_m}):
        goals = [(p[0], p[1]) for p in points_m if int(round(p[2] / home.floor_height_m)) == floor]
        try:
            route = plan_route(home, grids, start.xy, start_floor, goals, floor)
        except (SimError, GridError):
            continue
        if best is None or route_length_m(route) < route_length_m(best):
            best = route
    if best is None:
        raise SimError(f"none of {len(points_m)} view points is reachable from {start}")
    return best


def make_episode(
    home: Home,
    grids: Sequence[NavGrid],
    los: LineOfSight,
    goal: GoalSpec,
    start: BodyPose,
    episode_id: str,
    split: str = "custom",
    two_floors: bool = False,
    success_distance_m: float = SUCCESS_DISTANCE_M,
) -> ObjectNavEpisode:
    """An episode for a goal from a start pose; raises SimError if no object matches or none is reachable."""
    objects = [o for o in home.objects if goal.matches(o)]
    if not objects:
        raise SimError(
            f"no object in home {home.seed} matches goal {goal.text!r}; goals here: {[g.text for g in goal_specs(home)][:12]}"
        )
    vps = view_points(home, grids, los, objects, success_distance_m)
    geodesic = route_length_m(shortest_route(home, grids, start, vps))
    return ObjectNavEpisode(
        episode_id,
        split,
        home.seed,
        two_floors,
        start,
        goal,
        tuple(o.id for o in objects),
        tuple(vps),
        geodesic,
        success_distance_m,
    )


def sample_start(
    rng: np.random.Generator, home: Home, grids: Sequence[NavGrid], floor: int = 0, room_label: str | None = None
) -> BodyPose:
    """A random free start pose on a floor, connected to its doors (optionally inside a room type)."""
    g = grids[floor]
    doors = [d.position_m[:2] for d in home.doors if home.room(d.room_ids[0]).floor == floor]
    reach = np.isfinite(g.distance_field(doors))
    rows, cols = np.nonzero(reach)
    x = g.origin_xy_m[0] + (cols + 0.5) * g.resolution_m
    y = g.origin_xy_m[1] + (rows + 0.5) * g.resolution_m
    if room_label is not None:
        rooms = [r for r in home.rooms if r.label == room_label and r.floor == floor]
        inside = np.zeros(len(x), bool)
        for r in rooms:
            inside |= (x > r.min_xy_m[0]) & (x < r.max_xy_m[0]) & (y > r.min_xy_m[1]) & (y < r.max_xy_m[1])
        x, y = x[inside], y[inside]
    if len(x) == 0:
        raise SimError(f"home {home.seed} has no free start cell on floor {floor} in a {room_label or 'room'}")
    k = int(rng.integers(len(x)))
    return BodyPose(float(x[k]), float(y[k]), float(rng.uniform(-math.pi, math.pi)), floor * home.floor_height_m)


def episodes_for_home(home: Home, n: int, seed: int, split: str = "custom", two_floors: bool = False) -> list[ObjectNavEpisode]:
    """n episodes in one home from random starts: goals are labels (60 %), colour + label (25 %)
    and the sitting-person goals (15 %) where the home has them."""
    rng = np.random.default_rng([seed, home.seed])
    grids, los = floor_grids(home), LineOfSight(home)
    specs = goal_specs(home)
    kinds = [
        [g for g in specs if not g.attributes],
        [g for g in specs if g.attributes and g.attributes[0] in COLOURS_RGB],
        [g for g in specs if g.attributes and g.attributes[0] not in COLOURS_RGB],
    ]
    weights = np.array([0.6, 0.25, 0.15]) * np.array([bool(k) for k in kinds])
    episodes: list[ObjectNavEpisode] = []
    for _ in range(8 * n):
        if len(episodes) == n:
            break
        kind = kinds[int(rng.choice(3, p=weights / weights.sum()))]
        goal = kind[int(rng.integers(len(kind)))]
        start = sample_start(rng, home, grids, floor=int(rng.integers(home.n_floors)))
        try:
            ep = make_episode(home, grids, los, goal, start, f"{split}-{home.seed}-{len(episodes)}", split, two_floors)
        except (SimError, GridError):
            continue
        if ep.geodesic_m >= MIN_START_GEODESIC_M:
            episodes.append(ep)
    if len(episodes) < n:
        raise SimError(f"home {home.seed} yielded only {len(episodes)} of {n} episodes; ask for fewer or use another home")
    return episodes


def episode_set(
    split: str, n_episodes: int, seed: int, episodes_per_home: int = 10, two_floors_fraction: float = 0.0
) -> list[ObjectNavEpisode]:
    """n_episodes ObjectNav episodes of a split (train/val/test: disjoint home seed ranges), by seed."""
    if split not in SPLIT_HOME_SEEDS:
        raise SimError(f"split {split!r} is not one of {sorted(SPLIT_HOME_SEEDS)}")
    seeds = SPLIT_HOME_SEEDS[split]
    rng = np.random.default_rng(seed)
    n_homes = math.ceil(n_episodes / episodes_per_home)
    picks = rng.choice(len(seeds), size=n_homes, replace=False)
    out: list[ObjectNavEpisode] = []
    for k, pick in enumerate(picks):
        two = bool(rng.random() < two_floors_fraction)
        home = generate_home(seeds[int(pick)], two_floors=two)
        out += episodes_for_home(home, min(episodes_per_home, n_episodes - len(out)), seed + k, split, two)
    return out


def sequential_task(
    home: Home,
    goal_texts: Sequence[str],
    start: BodyPose,
    task_id: str,
    split: str = "custom",
    two_floors: bool = False,
    success_distance_m: float = SUCCESS_DISTANCE_M,
) -> SequentialTask:
    """Goals one after another; leg k starts at the end of leg k-1's shortest route."""
    grids, los = floor_grids(home), LineOfSight(home)
    legs, here = [], start
    for k, text in enumerate(goal_texts):
        ep = make_episode(home, grids, los, goal_for_text(text), here, f"{task_id}-{k}", split, two_floors, success_distance_m)
        legs.append(ep)
        end = shortest_route(home, grids, here, ep.view_points_m)[-1]
        here = BodyPose(end[0], end[1], here.yaw_rad, end[2])
    return SequentialTask(task_id, split, home.seed, two_floors, start, tuple(legs))


def distance_to_goal_m(home: Home, episode: ObjectNavEpisode, pose: BodyPose) -> float:
    """Plan distance from a pose to the nearest valid goal object's footprint on the pose's floor (inf if none there)."""
    floor = pose.floor(home.floor_height_m)
    best = math.inf
    for oid in episode.goal_object_ids:
        o = home.object(oid)
        if home.room(o.room_id).floor == floor:
            best = min(best, float(_footprint_distance(o, np.array([pose.x_m]), np.array([pose.y_m]))[0]))
    return best


def is_success(
    home: Home,
    episode: ObjectNavEpisode,
    pose: BodyPose,
    los: LineOfSight | None = None,
    *,
    eye_height_m: float = EYE_HEIGHT_M,
    strict: bool = False,
) -> bool:
    """Whether stopping at pose reaches a goal: within the success distance (STRICT_SUCCESS_DISTANCE_M
    when strict) of a valid object's footprint and, when los is given, seeing it from eye height."""
    limit = STRICT_SUCCESS_DISTANCE_M if strict else episode.success_distance_m
    floor = pose.floor(home.floor_height_m)
    eye = np.array([[pose.x_m, pose.y_m, floor * home.floor_height_m + eye_height_m]])
    for oid in episode.goal_object_ids:
        o = home.object(oid)
        if home.room(o.room_id).floor != floor:
            continue
        if float(_footprint_distance(o, eye[:, 0], eye[:, 1])[0]) <= limit and (los is None or bool(sees(los, o, eye)[0])):
            return True
    return False
