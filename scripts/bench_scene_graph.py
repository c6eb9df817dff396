"""Benchmark the scene-graph builder on a simulated home: speed per stage, memory, accuracy.

Renders a scripted tour of a procedural home (rendering is not timed), then measures
- frame integration with label fusion (frames per second at 640x360 from the median frame time;
  target >= 30, twice the ZED's 15 Hz), against a plain open3d TSDF integration of the same
  frames in the same run, by the same statistic;
- the full graph update (objects, places, rooms, frontiers; then the Spark-DSG export) on the
  fully explored home (target >= 5 per second). Hydra does not run here, so no ratio to it is
  measured;
- peak resident memory (target < 1.5 GB);
speeds both in wall time and in this process's CPU time (the 2 shared cores are often busy with
other work, which inflates wall time but not CPU time);
- accuracy against the home's ground truth (sim.graph_scoring.score), and frontiers at doorways from a
  tour that leaves rooms unexplored. The builder gets the renderer's ground-truth labels and
  poses here, so this measures the builder alone: not the segmenter, not odometry drift.
The last line is `BENCH scene_graph key=value ...`.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from localnav_ros.adapters.markers import to_marker_array
from localnav_ros.scene_graph import PinholeCamera, SceneGraphBuilder, SceneGraphConfig, to_dsg_bytes
from localnav_ros.sim.graph_scoring import TourRecord, render_tour, score, tour_poses  # noqa: E402
from localnav_ros.sim.home import generate_home  # noqa: E402
from localnav_ros.vocab import load_labelspace

ZED_HZ = 15.0
CAMERA = PinholeCamera(640, 360, 262.0, 262.0, 320.0, 180.0)


def tsdf_fps(frames: list) -> float:
    """Frames per second of open3d's VoxelBlockGrid TSDF integration (0.05 m) of the same frames,
    from the median frame time, as the builder's figure."""
    import open3d as o3d
    import open3d.core as o3c

    grid = o3d.t.geometry.VoxelBlockGrid(
        attr_names=("tsdf", "weight"), attr_dtypes=(o3c.float32, o3c.float32), attr_channels=((1), (1)),
        voxel_size=0.05, block_resolution=16, block_count=8000, device=o3c.Device("CPU:0"),
    )
    K = o3c.Tensor(np.array([[CAMERA.fx, 0, CAMERA.cx], [0, CAMERA.fy, CAMERA.cy], [0, 0, 1]]), o3c.float64)
    inputs = []
    for frame in frames:
        depth = np.where(np.isfinite(frame.depth_m), frame.depth_m, 0.0).astype(np.float32)
        inputs.append((o3d.t.geometry.Image(o3c.Tensor(depth)), o3c.Tensor(np.linalg.inv(frame.T_map_optical), o3c.float64)))
    seconds = []
    for depth, extrinsic in inputs:
        start = time.perf_counter()
        blocks = grid.compute_unique_block_coordinates(depth, K, extrinsic, 1.0, 5.0)
        grid.integrate(blocks, depth, K, extrinsic, 1.0, 5.0)
        seconds.append(time.perf_counter() - start)
    return 1.0 / float(np.median(seconds))


def build(home, room_ids: list[int], seed: int) -> tuple[SceneGraphBuilder, list, TourRecord, float, float]:
    """Render a tour, integrate it; returns median wall and CPU seconds per frame too."""
    record = TourRecord(set())
    frames = list(render_tour(home, tour_poses(home, room_ids), CAMERA, seed=seed, record=record))
    builder = SceneGraphBuilder(SceneGraphConfig(), load_labelspace())
    wall, cpu = [], []
    for frame in frames:
        start, start_cpu = time.perf_counter(), time.process_time()
        builder.integrate(frame)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return builder, frames, record, float(np.median(wall)), float(np.mean(cpu))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 4-room home and few repeats (CI smoke run)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    home = generate_home(args.seed, n_rooms=4 if args.quick else 9)
    area_m2 = sum((r.max_xy_m[0] - r.min_xy_m[0]) * (r.max_xy_m[1] - r.min_xy_m[1]) for r in home.rooms)
    room_ids = [r.id for r in home.rooms]
    builder, frames, record, median_s, cpu_s = build(home, room_ids, args.seed)
    print(f"home seed {args.seed}: {len(home.rooms)} rooms, {area_m2:.0f} m2, {len(home.objects)} objects; "
          f"{len(frames)} frames {CAMERA.width}x{CAMERA.height}; frame counts {dict(builder.frame_counts)}")
    print(f"machine load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores: wall times include waiting "
          f"for the CPU; CPU-time figures count only this process's own work")
    integration_fps, integration_cpu_fps = 1.0 / median_s, 1.0 / cpu_s
    print(f"integration with label fusion: {integration_fps:.1f} fps wall (median frame {median_s * 1e3:.1f} ms), "
          f"{integration_cpu_fps:.1f} fps CPU time; target 30 = 2x ZED {ZED_HZ:.0f} Hz; "
          f"ratio {integration_fps / (2 * ZED_HZ):.2f} wall, {integration_cpu_fps / (2 * ZED_HZ):.2f} CPU")
    repeats = 3 if args.quick else 10
    stage_totals: dict[str, list[float]] = {}
    update_s, update_cpu_s, export_s = [], [], []
    for k in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        graph = builder.update(k, timer=time.process_time, reuse=False)
        update_s.append(time.perf_counter() - start)
        update_cpu_s.append(time.process_time() - start_cpu)
        for name, ms in builder.stage_ms.items():
            stage_totals.setdefault(name, []).append(ms)
        start_cpu = time.process_time()
        to_dsg_bytes(graph)
        to_marker_array(graph, "odom")
        export_s.append(time.process_time() - start_cpu)
    update_hz = 1.0 / float(np.median(update_s))
    update_cpu_hz = 1.0 / float(np.median(update_cpu_s))
    with_export_hz = 1.0 / float(np.median(np.add(update_cpu_s, export_s)))
    split = ", ".join(f"{name} {np.median(ms):.1f} ms" for name, ms in stage_totals.items())
    print(f"full graph update: {update_hz:.1f} /s wall, {update_cpu_hz:.1f} /s CPU time (CPU split: {split}); "
          f"with Spark-DSG export + markers {with_export_hz:.1f} /s CPU time (export {np.median(export_s) * 1e3:.1f} ms); "
          f"target 5 /s")
    print(f"graph: {len(graph.objects)} objects, {len(graph.places)} places, {len(graph.rooms)} rooms, "
          f"{len(graph.frontiers)} frontiers; voxel map {builder.map.shape} = {builder.map.logodds.size / 1e6:.1f} M voxels")
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    map_mb = (builder.map.logodds.nbytes + builder.map.label.nbytes + builder.map.votes.nbytes) / 2**20
    print(f"peak resident memory {rss_mb:.0f} MB for the whole process (renderer and {len(frames)} frames included; "
          f"voxel map arrays {map_mb:.0f} MB); target < 1500 MB")
    baseline_fps = tsdf_fps(frames)
    print(f"baseline open3d TSDF integration of the same {len(frames)} frames (no labels, no free space, all cores): "
          f"{baseline_fps:.1f} fps wall (median frame); ours / baseline {integration_fps / baseline_fps:.2f}")
    accuracy = score(graph, home, record.seen_object_ids)
    print(f"accuracy (explored; ground-truth labels and poses): {accuracy}")
    partial, _, partial_record, _, _ = build(home, room_ids[:2], args.seed + 1)
    frontier_accuracy = score(partial.update(0), home, partial_record.seen_object_ids)
    print(f"frontiers (2 rooms explored): {frontier_accuracy.doors_with_frontier} of "
          f"{frontier_accuracy.doors_to_unexplored} doorways into unexplored space have a frontier within 1 m")
    print(
        f"BENCH scene_graph integration_fps={integration_fps:.1f} integration_cpu_fps={integration_cpu_fps:.1f} "
        f"tsdf_baseline_fps={baseline_fps:.1f} update_hz={update_hz:.2f} update_cpu_hz={update_cpu_hz:.2f} "
        f"update_with_export_cpu_hz={with_export_hz:.2f} rss_mb={rss_mb:.0f} frames={len(frames)} recall={accuracy.object_recall:.3f} "
        f"precision={accuracy.object_precision:.3f} centroid_err_m={accuracy.median_centroid_error_m:.3f} "
        f"rooms={accuracy.rooms_predicted}/{accuracy.rooms_true} place_room_acc={accuracy.place_room_accuracy:.3f} "
        f"doors_with_frontier={frontier_accuracy.doors_with_frontier}/{frontier_accuracy.doors_to_unexplored} "
        f"area_m2={area_m2:.0f}"
    )


if __name__ == "__main__":
    main()
