"""The navigator on a small generated simulator home, moved by the closed loop's privileged mode.

The scene graph is the home's ground truth (places every 0.5 m on the free navigation grid,
rooms, objects), so these tests check the action semantics against the simulator's own geometry
and success rule (within 1.0 m of the object's footprint), apart from graph-building errors.
"""

import math

import numpy as np
import pytest

from localnav_ros.navigator.config import NavigatorConfig
from localnav_ros.navigator.navigator import Navigator
from localnav_ros.navigator.types import DecisionIn, DecisionRequestOut, PointGoalOut
from localnav_ros.scene_graph.types import ObjectNode, PlaceNode, RoomNode, SceneGraph
from localnav_ros.sim.agents import BodyPose
from localnav_ros.sim.home import generate_home
from localnav_ros.sim.routes import home_grid
from localnav_ros.sim.simulation import Simulation
from localnav_ros.vocab import NavState

S = 1_000_000_000
SPACING_M = 0.5


@pytest.fixture(scope="module")
def world():
    home = generate_home(3, n_rooms=4)
    grid = home_grid(home)
    return home, grid, ground_truth_graph(home, grid)


def ground_truth_graph(home, grid) -> SceneGraph:
    graph = SceneGraph(stamp_ns=1)
    cells = {}
    xs = [r.min_xy_m[0] for r in home.rooms] + [r.max_xy_m[0] for r in home.rooms]
    ys = [r.min_xy_m[1] for r in home.rooms] + [r.max_xy_m[1] for r in home.rooms]
    for i, x in enumerate(np.arange(min(xs) + 0.25, max(xs), SPACING_M)):
        for j, y in enumerate(np.arange(min(ys) + 0.25, max(ys), SPACING_M)):
            room = home.room_at((x, y))
            if grid.is_free((x, y)) and room is not None:
                pid = len(cells) + 1
                cells[(i, j)] = pid
                graph.places[pid] = PlaceNode(pid, (float(x), float(y), 0.0), room_id=room.id)
    for (i, j), pid in cells.items():
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            other = cells.get((i + di, j + dj))
            if other and grid.line_of_sight(graph.places[pid].position_m[:2], graph.places[other].position_m[:2]):
                graph.place_edges.append((pid, other))
    for room in home.rooms:
        centre = ((room.min_xy_m[0] + room.max_xy_m[0]) / 2, (room.min_xy_m[1] + room.max_xy_m[1]) / 2, 0.0)
        place_ids = tuple(pid for pid, p in graph.places.items() if p.room_id == room.id)
        graph.rooms[room.id] = RoomNode(room.id, centre, room.label, place_ids)
    for o in home.objects:
        graph.objects[o.id] = ObjectNode(o.id, o.label, o.position_m, o.bbox_min_m, o.bbox_max_m, room_id=o.room_id)
    return graph


def footprint_distance_m(obj, x, y):
    dx = max(obj.bbox_min_m[0] - x, 0.0, x - obj.bbox_max_m[0])
    dy = max(obj.bbox_min_m[1] - y, 0.0, y - obj.bbox_max_m[1])
    return math.hypot(dx, dy)


def run_episode(world, answers, start_xy=(1.0, 1.0)):
    """Answer each request, once the carrier has settled, with the next (action, argument); the carrier
    takes one step per 0.5 s. Returns the navigator, its requests, each settled pose (x, y, yaw)
    and where the carrier was as each request went out (x, y)."""
    home, grid, graph = world
    sim = Simulation(home, BodyPose(start_xy[0], start_xy[1], 0.0))
    nav, now, answers = Navigator(NavigatorConfig(check_on_arrival=False)), 0, list(answers)
    requests, settled, arrived = [], [], []
    pending = nav.add_task("t1", "something", now) + nav.on_graph(graph, now)
    pose = sim.pose
    pending += nav.on_odometry((pose.x_m, pose.y_m, 0.6), pose.yaw_rad, now)
    for _ in range(2000):
        for out in pending:
            if isinstance(out, PointGoalOut):
                sim.go_to(out.goal.position_m[:2], out.goal.yaw_rad)
            elif isinstance(out, DecisionRequestOut):
                requests.append(out)
                arrived.append(sim.pose.xy)
        pending = []
        if nav.results:
            break
        if nav.status(now).state == NavState.DECIDING and not sim.busy:
            settled.append((sim.pose.x_m, sim.pose.y_m, sim.pose.yaw_rad))
            if not answers:
                break
            action, argument = answers.pop(0)
            pending = nav.on_decision(DecisionIn(requests[-1].request_id, action, argument), now)
            continue
        now += S // 2
        sim.step()
        pose = sim.pose
        pending = nav.on_odometry((pose.x_m, pose.y_m, 0.6), pose.yaw_rad, now) + nav.tick(now)
    return nav, requests, settled, arrived


def test_navigate_stops_within_the_success_distance_of_each_target_in_a_generated_home(world):
    home, _, graph = world
    targets = [o.id for o in home.objects if o.label in ("refrigerator", "toilet", "bed", "tv_monitor")]
    script = [("navigate", str(t)) for t in targets] + [("done", ""), ("yes", "")]  # done(), then its target check
    nav, requests, settled, arrived = run_episode(world, script)
    assert [line.split(":")[1] for line in nav.results[0].history[:-1]] == [" reached"] * len(targets)
    for target, (x, y, yaw), (ax, ay) in zip(targets, settled[1:], arrived[1:]):
        obj = graph.objects[target]
        assert footprint_distance_m(obj, x, y) <= 0.75, (obj.label, x, y)
        # Where arrival was declared (up to 0.75 m short of the spot) is inside the success zone too.
        assert footprint_distance_m(obj, ax, ay) <= 1.0, (obj.label, ax, ay)
        facing = math.atan2(obj.position_m[1] - y, obj.position_m[0] - x)
        assert abs((yaw - facing + math.pi) % (2 * math.pi) - math.pi) < math.radians(35), obj.label
    assert nav.results[0].succeeded


def test_explore_turns_a_full_circle_at_the_room_centre_and_reports_the_window(world):
    home, _, _ = world
    bedroom = next(r for r in home.rooms if r.label == "bedroom")
    nav, requests, settled, _ = run_episode(world, [("explore", str(bedroom.id))])
    request = requests[-1]
    assert request.history == (f"explore(R({bedroom.id})): reached (looked around)",)
    assert request.lookaround_end_ns - request.lookaround_start_ns >= 5 * S // 2  # six 60 degree turns, 0.5 s each
    x, y, _ = settled[-1]
    assert home.room_at((x, y)).id == bedroom.id
