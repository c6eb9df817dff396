"""The 3D scene graph: voxel map with label fusion, objects, places, rooms, frontiers, Spark-DSG IO.

`SceneGraphBuilder` turns Frames (depth + labels + T_map_optical) into a `SceneGraph` (the plain
dataclasses every consumer reads); `spark_io` writes it as Hydra's DynamicSceneGraph / DsgUpdate
payload and reads ours or real Hydra's back; `markers` draws it for RViz.
"""

from localnav_ros.scene_graph.builder import FrameStatus, SceneGraphBuilder
from localnav_ros.scene_graph.config import (
    PAPER_FRONTIER_SPLIT_SCALE_M,
    PAPER_MIN_FRONTIER_VOXELS,
    PAPER_ROOM_MODULARITY_GAMMA,
    PAPER_VOXEL_SIZE_M,
    SceneGraphConfig,
)
from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.frames import Frame, PinholeCamera
from localnav_ros.scene_graph.spark_io import (
    from_dsg_bytes,
    from_spark_dsg,
    load_scene_graph,
    node_symbol_values,
    to_dsg_bytes,
    to_spark_dsg,
)
from localnav_ros.scene_graph.sync import FrameAssembler, chain_static_transforms
from localnav_ros.scene_graph.types import Frontier, ObjectNode, PlaceNode, RoomNode, SceneGraph

__all__ = [
    "PAPER_FRONTIER_SPLIT_SCALE_M",
    "PAPER_MIN_FRONTIER_VOXELS",
    "PAPER_ROOM_MODULARITY_GAMMA",
    "PAPER_VOXEL_SIZE_M",
    "Frame",
    "FrameAssembler",
    "FrameStatus",
    "Frontier",
    "ObjectNode",
    "PinholeCamera",
    "PlaceNode",
    "RoomNode",
    "SceneGraph",
    "SceneGraphBuilder",
    "SceneGraphConfig",
    "SceneGraphError",
    "chain_static_transforms",
    "from_dsg_bytes",
    "from_spark_dsg",
    "load_scene_graph",
    "node_symbol_values",
    "to_dsg_bytes",
    "to_spark_dsg",
]
