"""Benchmark the SRU planner: PointGoal success, SPL and collisions in unseen homes, and step time.

    .venv/bin/python scripts/bench_planner.py            # 100 episodes in 20 held-out homes
    .venv/bin/python scripts/bench_planner.py --quick    # 10 episodes in 5 homes (CI smoke run)
    .venv/bin/python scripts/bench_planner.py --depth-noise  # the same with the ZED2i's depth errors
    .venv/bin/python scripts/bench_planner.py --split val --weights W  # 400 episodes in 80 validation homes

Weights and training recipes are chosen on `--split val` (val400) and reported on the test split,
whose homes played no part in choosing them.

Episodes have 2-10 m geodesic distance in homes whose seeds the training never saw; the
privileged expert runs the same episodes as the reference. Both go through the same controller
(goal tolerance 0.75 m, quadruped safety layer). Step time is preprocessing (a 640x360 ZED
depth image down to 40x64) plus one network step, measured against the 200 ms control period,
on torch and on onnxruntime (the weights exported to a temporary .onnx, as the robot runs them,
one onnxruntime thread); the whole controller tick (that plus the safety layer, its obstacle
memory and the route) is timed too, median and largest (a tick that replans the route).
Last line: `BENCH planner key=value ...`.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from localnav_ros.planner.controller import ControllerConfig, PlannerController
from localnav_ros.planner.model import DEFAULT_WEIGHTS, SruPlanner
from localnav_ros.sim import SPLIT_HOME_SEEDS
from localnav_ros.training.sru.dagger import ImitationSource
from localnav_ros.training.sru.expert import ExpertConfig
from localnav_ros.training.sru.export import ExportResult, export_onnx
from localnav_ros.training.sru.rollout import EpisodeResult, RolloutConfig, SimWorld, run_episode, sample_episodes

# The first homes of the sim's splits (training uses train-split homes); each gives 5 episodes:
# 100 test episodes, 400 validation ones ("val400").
HOME_SEEDS = {"test": SPLIT_HOME_SEEDS["test"][:20], "val": SPLIT_HOME_SEEDS["val"][:80]}
CONTROL_PERIOD_MS = 200.0


def summarise(results: list[EpisodeResult]) -> dict[str, float]:
    """Success rate, SPL, % of steps in collision and recoveries per episode of a set of episodes."""
    steps = sum(r.steps for r in results)
    return {"sr": float(np.mean([r.success for r in results])), "spl": float(np.mean([r.spl for r in results])),
            "collision_pct": 100.0 * sum(r.collisions for r in results) / max(steps, 1),
            "recoveries": float(np.mean([r.recoveries for r in results]))}


def step_time_ms(planner: SruPlanner, repeats: int) -> tuple[float, float]:
    """Median wall and CPU time (ms) of preprocessing + one network step on a 640x360 depth image.

    CPU time is reported beside wall time because on a shared machine wall time includes the
    time other processes held the core.
    """
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 8.0, (360, 640)).astype(np.float32)
    state = rng.normal(size=16).astype(np.float32)
    wall, cpu = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        planner.step(depth, state)
        wall.append((time.perf_counter() - t) * 1e3)
        cpu.append((time.process_time() - c) * 1e3)
    planner.reset()
    return statistics.median(wall), statistics.median(cpu)


def tick_time_ms(planner: SruPlanner, repeats: int) -> tuple[float, float]:
    """Median and largest wall time (ms) of a whole controller tick on a 640x360 depth image: the
    network step plus the safety layer with its obstacle memory and the route, while the base
    drives forward toward a goal 50 m away (a route grid of 58 x 8 m, replanned every 5th tick)."""
    rng = np.random.default_rng(1)
    controller = PlannerController(ControllerConfig(), planner)
    controller.set_goal(np.array([50.0, 0.0, 0.0]), "bench", 0)
    wall = []
    for k in range(1, repeats + 1):
        now_ns = k * 200_000_000
        T = np.eye(4)
        T[0, 3] = 0.1 * k
        controller.on_depth(rng.uniform(0.3, 8.0, (360, 640)).astype(np.float32), now_ns)
        controller.on_odom(T, np.array([0.5, 0.0, 0.0]), np.zeros(3), now_ns)
        controller.on_enable(True, now_ns)
        t = time.perf_counter()
        controller.tick(now_ns)
        wall.append((time.perf_counter() - t) * 1e3)
    planner.reset()
    return statistics.median(wall), max(wall)


def onnx_step_time_ms(weights: Path, repeats: int) -> tuple[float, float, ExportResult]:
    """step_time_ms of the weights exported to ONNX and run on onnxruntime, and the export's check."""
    with tempfile.TemporaryDirectory() as folder:
        export = export_onnx(weights, Path(folder) / "sru_policy.onnx")
        wall_ms, cpu_ms = step_time_ms(SruPlanner.load(export.path), repeats)
    return wall_ms, cpu_ms, export


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="10 episodes in 5 homes")
    parser.add_argument("--split", choices=sorted(HOME_SEEDS), default="test",
                        help="test: the benchmark; val: the 400 episodes weights are chosen on")
    parser.add_argument("--weights", type=Path, default=DEFAULT_WEIGHTS)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (1: what one planner core gets)")
    parser.add_argument("--depth-noise", action="store_true",
                        help="render the ZED2i's depth errors (noise, holes, range limits) instead of clean depth")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    homes, per_home = (HOME_SEEDS[args.split][:5], 2) if args.quick else (HOME_SEEDS[args.split], 5)
    planner = SruPlanner.load(args.weights)
    rollout = RolloutConfig()
    policy_results, expert_results = [], []
    t0 = time.monotonic()
    for seed in homes:
        world = SimWorld(seed, depth_noise=args.depth_noise)
        for i, episode in enumerate(sample_episodes(world, per_home, seed=seed)):
            policy_results.append(run_episode(world, episode, planner, rollout))
            expert = ImitationSource(ExpertConfig(), (*world.planning_grids, world.navgrid), episode.goal_xy, None, 1.0, seed=i)
            expert_results.append(run_episode(world, episode, expert, rollout, pose_listener=expert.observe_pose))
    policy, expert = summarise(policy_results), summarise(expert_results)
    step_ms, step_cpu_ms = step_time_ms(planner, 50 if args.quick else 300)
    onnx_ms, onnx_cpu_ms, export = onnx_step_time_ms(args.weights, 50 if args.quick else 300)
    tick_ms, tick_max_ms = tick_time_ms(planner, 50 if args.quick else 300)
    depth = "ZED2i depth errors" if args.depth_noise else "clean depth"
    print(f"{len(policy_results)} episodes in {len(homes)} unseen {args.split} homes, {depth}, "
          f"{time.monotonic() - t0:.0f} s")
    for name, r in (("planner", policy), ("expert ", expert)):
        print(f"  {name}: success {r['sr']:.1%}, SPL {r['spl']:.3f}, steps in collision {r['collision_pct']:.2f}%, "
              f"recoveries per episode {r['recoveries']:.2f}")
    print(f"  planner/expert: success {policy['sr'] / max(expert['sr'], 1e-9):.2f}, SPL {policy['spl'] / max(expert['spl'], 1e-9):.2f}")
    print(f"  step (preprocess + network, {args.threads} thread): median {step_ms:.2f} ms = "
          f"{step_ms / CONTROL_PERIOD_MS:.1%} of the {CONTROL_PERIOD_MS:.0f} ms control period (CPU time {step_cpu_ms:.2f} ms)")
    print(f"  step on onnxruntime (1 thread): median {onnx_ms:.2f} ms = {onnx_ms / CONTROL_PERIOD_MS:.1%} of the period "
          f"(CPU time {onnx_cpu_ms:.2f} ms); |onnxruntime - torch| at most {export.max_abs_difference:.1e}")
    print(f"  whole controller tick (step + safety layer with obstacle memory + route): median {tick_ms:.2f} ms = "
          f"{tick_ms / CONTROL_PERIOD_MS:.1%} of the period, largest {tick_max_ms:.2f} ms (a route replan)")
    print(f"BENCH planner split={args.split} episodes={len(policy_results)} depth_noise={int(args.depth_noise)} sr={policy['sr']:.3f} spl={policy['spl']:.3f} "
          f"collision_pct={policy['collision_pct']:.2f} recoveries={policy['recoveries']:.2f} expert_sr={expert['sr']:.3f} expert_spl={expert['spl']:.3f} "
          f"expert_collision_pct={expert['collision_pct']:.2f} step_ms={step_ms:.2f} step_cpu_ms={step_cpu_ms:.2f} "
          f"step_fraction_of_period={step_ms / CONTROL_PERIOD_MS:.4f} tick_ms={tick_ms:.2f} tick_max_ms={tick_max_ms:.2f} "
          f"onnx_step_ms={onnx_ms:.2f} onnx_step_cpu_ms={onnx_cpu_ms:.2f} onnx_max_abs_diff={export.max_abs_difference:.1e}")


if __name__ == "__main__":
    main()
