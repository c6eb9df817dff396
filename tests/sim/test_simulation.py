"""The closed loop's privileged mode: the poses it teleports through are ones a camera carrier can make."""

import math

import numpy as np

from localnav_ros.geometry import wrap_angle
from localnav_ros.scene_graph.config import SceneGraphConfig
from localnav_ros.scene_graph.pose_gate import PoseGate, PoseVerdict
from localnav_ros.sim.agents import BodyPose
from localnav_ros.sim.episodes import sample_start
from localnav_ros.sim.home import generate_home
from localnav_ros.sim.routes import floor_grids
from localnav_ros.sim.simulation import Simulation, SimulationConfig


def test_a_goal_behind_the_carrier_is_reached_by_turning_on_the_spot_first_and_no_frame_is_a_jump():
    home = generate_home(3, n_rooms=4)
    rng = np.random.default_rng(0)
    grids = floor_grids(home)
    start = sample_start(rng, home, grids)
    goal = next(p for p in (sample_start(rng, home, grids) for _ in range(100))
                if math.dist(p.xy, start.xy) > 3.0)
    away = math.atan2(goal.y_m - start.y_m, goal.x_m - start.x_m) + math.pi
    config = SimulationConfig()
    sim = Simulation(home, BodyPose(start.x_m, start.y_m, wrap_angle(away), start.z_m), config)
    assert sim.go_to_map(goal.xy, None)

    gate = PoseGate(SceneGraphConfig())
    period_ns = int(config.frame_period_s * 1e9)
    verdicts = [gate.check(0, sim.agent.T_map_optical())]
    yaws, positions = [sim.pose.yaw_rad], [sim.pose.xy]
    frame = 0
    while sim.busy:
        sim.step()
        frame += 1
        verdicts.append(gate.check(frame * period_ns, sim.agent.T_map_optical()))
        yaws.append(sim.pose.yaw_rad)
        positions.append(sim.pose.xy)

    assert set(verdicts) == {PoseVerdict.ACCEPT}
    turns = np.abs([wrap_angle(b - a) for a, b in zip(yaws, yaws[1:])])
    assert turns.max() <= math.radians(config.turn_step_deg) + 1e-9
    # The first frames turn on the spot; only then does the carrier walk.
    assert positions[1] == positions[0] and turns[0] > 0.0
    assert math.dist(positions[-1], goal.xy) < 0.3
