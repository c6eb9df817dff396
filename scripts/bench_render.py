"""Benchmark the home simulator: RGB-D + label frames per second at 640x360, home generation time,
and the time to build a 100-episode evaluation set.

Ratios printed: against the targets of issue 3 (20 frames/s; a home and 100 episodes in under a
minute) and against the floor of per-pixel ray casting measured in the same run (open3d casting
one ray per pixel at a single box: no scene complexity, no shading, no labels).

    python scripts/bench_render.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from localnav_ros.sim import ZED2I_640X360, Renderer, ZedDepthModel, generate_home
from localnav_ros.sim.agents import camera_pose, teleport_poses
from localnav_ros.sim.boxes import Box, boxes_to_mesh
from localnav_ros.sim.episodes import episode_set
from localnav_ros.sim.routes import floor_grids, plan_route


def _per_pixel_floor_fps(poses: list[np.ndarray]) -> float:
    """Frames/s of open3d casting one ray per pixel at a single box: the cost floor of per-pixel ray casting."""
    import open3d as o3d

    v, t, _, _ = boxes_to_mesh([Box((-20.0, -20.0, -1.0), (20.0, 20.0, 5.0), 0, 1)])
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(t.astype(np.uint32)))
    k = ZED2I_640X360
    u, w = np.meshgrid(np.arange(k.width), np.arange(k.height))
    dirs = np.stack([(u - k.cx) / k.fx, (w - k.cy) / k.fy, np.ones(u.shape)], -1).reshape(-1, 3)
    start = time.perf_counter()
    for T in poses:
        rays = np.concatenate([np.broadcast_to(T[:3, 3], dirs.shape), dirs @ T[:3, :3].T], axis=1).astype(np.float32)
        scene.cast_rays(o3d.core.Tensor(rays))
    return len(poses) / (time.perf_counter() - start)


def _fps(renderer: Renderer, poses: list[np.ndarray], noise: ZedDepthModel | None = None) -> tuple[float, float]:
    """(frames per second of wall time, CPU milliseconds per frame over all threads)."""
    rng = np.random.default_rng(0)
    renderer.render(poses[0])  # warm-up
    start, cpu = time.perf_counter(), time.process_time()
    for T in poses:
        frame = renderer.render(T)
        if noise is not None:
            noise.apply(frame.depth_m, rng)
    return len(poses) / (time.perf_counter() - start), (time.process_time() - cpu) * 1000.0 / len(poses)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: few frames, homes and episodes")
    args = parser.parse_args()
    n_frames, n_homes, n_episodes = (20, 2, 10) if args.quick else (200, 10, 100)

    start = time.perf_counter()
    homes = [generate_home(seed) for seed in range(n_homes)]
    home_gen_s = (time.perf_counter() - start) / n_homes
    print(
        f"home generation: {home_gen_s:.3f} s per home over {n_homes} homes "
        f"({np.mean([len(h.triangles) for h in homes]):.0f} triangles, {np.mean([len(h.objects) for h in homes]):.1f} objects)"
    )

    home = homes[0]
    grids = floor_grids(home)
    a = grids[0].nearest_free(home.doors[0].position_m[:2])
    b = grids[0].nearest_free(home.objects[-1].position_m[:2])
    walk = teleport_poses(plan_route(home, grids, a, 0, [b], 0), 0.1)
    poses = [camera_pose(walk[k % len(walk)], 1.5) for k in range(n_frames)]
    renderer = Renderer(home, ZED2I_640X360)
    fps, cpu_ms = _fps(renderer, poses)
    fps_noise, _ = _fps(renderer, poses, ZedDepthModel())
    floor_fps = _per_pixel_floor_fps(poses)
    print(
        f"render 640x360 RGB + depth + instance + category: {fps:.1f} frames/s ({fps / 20.0:.2f}x the 20 fps target); "
        f"with the ZED depth model: {fps_noise:.1f} frames/s; {cpu_ms:.1f} CPU ms per frame "
        f"(wall-clock fps depends on what else the {os.cpu_count()} cores run: load {os.getloadavg()[0]:.1f})"
    )
    print(
        f"open3d per-pixel floor (one ray per pixel at a single box, no shading or labels): {floor_fps:.1f} frames/s; "
        f"our subsampled render runs at {fps / floor_fps:.2f}x that floor"
    )

    start = time.perf_counter()
    episodes = episode_set("val", n_episodes, seed=0)
    episodes_s = time.perf_counter() - start
    episodes100_s = episodes_s * 100.0 / len(episodes)
    print(
        f"episode set: {len(episodes)} episodes in {episodes_s:.2f} s -> {episodes100_s:.2f} s per 100 "
        f"({'measured' if len(episodes) == 100 else 'scaled from ' + str(len(episodes))}); "
        f"home + 100 episodes = {(home_gen_s + episodes100_s) / 60.0:.2f}x the one-minute target"
    )
    print(
        f"BENCH render fps={fps:.1f} fps_with_noise={fps_noise:.1f} cpu_ms_per_frame={cpu_ms:.1f} open3d_floor_fps={floor_fps:.1f} "
        f"home_gen_s={home_gen_s:.3f} episodes100_s={episodes100_s:.2f} episodes_measured={len(episodes)} "
        f"load1={os.getloadavg()[0]:.1f} cpus={os.cpu_count()}"
    )


if __name__ == "__main__":
    main()
