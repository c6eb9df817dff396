"""The scene-graph builder's configuration: one frozen dataclass with the paper's defaults named.

Paper values (LocalNav, ETH Zurich 2026, table of scene-graph parameters): voxel size 0.05 m,
frontier split scale 0.5 m, at least 45 voxels per frontier, modularity resolution gamma 2.0.
Everything else is ours, chosen for a ZED2i at 640x360 on a handheld or quadruped (camera 0.5 to
1.5 m above the floor) and measured by scripts/bench_scene_graph.py.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from localnav_ros.scene_graph.errors import SceneGraphError

PAPER_VOXEL_SIZE_M = 0.05
PAPER_FRONTIER_SPLIT_SCALE_M = 0.5
PAPER_MIN_FRONTIER_VOXELS = 45
PAPER_ROOM_MODULARITY_GAMMA = 2.0


@dataclass(frozen=True)
class SceneGraphConfig:
    """Every tunable of the voxel map, objects, places, rooms and frontiers.

    Ranges are along the ray (Euclidean from the camera); min_range_m applies to z-depth, as the
    ZED's own minimum does. surface_pixel_stride 0 picks the largest stride whose samples still lie
    at most one voxel apart at max_range_m (2 for a ZED2i at 640x360, 1 for smaller images), so a
    surface never breaks into disconnected voxels.

    Heights are metres above the floor; the floor is `floor_z_m` in the map frame, or estimated
    from the map (the lowest well-populated layer of occupied voxels) when None.
    """

    # Voxel map.
    voxel_size_m: float = PAPER_VOXEL_SIZE_M
    min_range_m: float = 0.3
    max_range_m: float = 5.0
    surface_pixel_stride: int = 0
    free_pixel_stride: int = 8
    free_surface_margin_m: float = 0.1
    carve_too_far: bool = True
    # The camera's own path is free space: a column of this radius, from the camera down this far,
    # is carved along it (joins rooms through doorways the depth rays only grazed). 0 disables.
    # The radius spans the blind zone in front of a hand-held camera: at 1.5 m, pitched 0.08 rad
    # down with a 69 degree vertical field of view, its rays first enter the obstacle band 0.37 m
    # ahead; a narrower column can leave the start on an island of places ("unreachable", "no
    # frontier"; docs/journal.md).
    traversed_radius_m: float = 0.4
    traversed_depth_m: float = 0.45
    hit_logodds: int = 4
    miss_logodds: int = 1
    max_logodds: int = 40
    map_margin_m: float = 2.0
    max_map_voxels: int = 120_000_000
    # Odometry sanity: motion between consecutive poses beyond speed * dt + tolerance is a jump.
    max_speed_mps: float = 3.0
    max_angular_speed_radps: float = 4.0
    jump_tolerance_m: float = 0.3
    jump_tolerance_rad: float = 0.5
    jump_reset_frames: int = 3
    # Floor and height bands (metres above the floor).
    floor_z_m: float | None = None
    # A floor tilted more than this against the map frame is warned about (an odom frame not levelled).
    max_floor_tilt_deg: float = 2.0
    obstacle_band_m: tuple[float, float] = (0.1, 1.2)
    frontier_band_m: tuple[float, float] = (0.1, 1.5)
    # Objects.
    min_object_voxels: int = 12
    object_merge_distance_m: float = 0.0
    # Places and rooms.
    place_resolution_m: float = 0.3
    min_place_free_fraction: float = 0.3
    room_modularity_gamma: float = PAPER_ROOM_MODULARITY_GAMMA
    room_clearance_thresholds_m: tuple[float, ...] = tuple(round(0.3 + 0.05 * i, 2) for i in range(21))
    min_room_area_m2: float = 1.5
    # Frontiers.
    frontier_split_scale_m: float = PAPER_FRONTIER_SPLIT_SCALE_M
    min_frontier_voxels: int = PAPER_MIN_FRONTIER_VOXELS
    near_door_radius_m: float = 1.0
    near_stairs_radius_m: float = 1.0
    door_label_names: tuple[str, ...] = ("door",)
    stairs_label_names: tuple[str, ...] = ("stairs",)

    def __post_init__(self) -> None:
        if not 0.01 <= self.voxel_size_m <= 0.5:
            raise SceneGraphError(f"voxel_size_m={self.voxel_size_m} is outside 0.01..0.5 m; the paper uses 0.05")
        if not 0 < self.min_range_m < self.max_range_m:
            raise SceneGraphError(
                f"range {self.min_range_m}..{self.max_range_m} m is empty; set 0 < min_range_m < max_range_m"
            )
        if self.surface_pixel_stride < 0 or self.free_pixel_stride < 1:
            raise SceneGraphError(
                f"pixel strides must be >= 1 (surface: 0 = automatic), got surface {self.surface_pixel_stride}, "
                f"free {self.free_pixel_stride}"
            )
        if self.place_resolution_m < 2 * self.voxel_size_m:
            raise SceneGraphError(
                f"place_resolution_m={self.place_resolution_m} must be at least two voxels ({2 * self.voxel_size_m} m)"
            )
        if self.map_margin_m < 2 * self.voxel_size_m:
            raise SceneGraphError(
                f"map_margin_m={self.map_margin_m} must be at least two voxels: neighbour lookups rely on an "
                f"unobserved margin around the map"
            )
        if not (self.traversed_radius_m >= 0 and self.traversed_depth_m >= 0):
            raise SceneGraphError(
                f"traversed_radius_m={self.traversed_radius_m} and traversed_depth_m={self.traversed_depth_m} must be "
                f">= 0 (0 turns the camera-path carving off)"
            )
        for name in ("obstacle_band_m", "frontier_band_m"):
            low, high = getattr(self, name)
            if not low < high:
                raise SceneGraphError(f"{name}={getattr(self, name)} is empty; give (low, high) with low < high")

    @staticmethod
    def from_dict(values: dict[str, Any]) -> SceneGraphConfig:
        """A config from a YAML/ROS-parameter mapping; unknown keys are an error naming the known ones."""
        known = {f.name: f for f in fields(SceneGraphConfig)}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise SceneGraphError(f"unknown scene-graph parameters {unknown}; known: {sorted(known)}")
        converted: dict[str, Any] = {}
        for key, value in values.items():
            default = getattr(SceneGraphConfig, key, None)
            converted[key] = tuple(value) if isinstance(default, tuple) and value is not None else value
        return SceneGraphConfig(**converted)
