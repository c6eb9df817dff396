"""Spark-DSG interop: our SceneGraph to a DynamicSceneGraph as Hydra writes it, and back.

Layout (Hydra's): objects on layer 2 ('O'), places on layer 3 ('p', real_place=true), frontiers
on layer 3 as non-real places ('f', real_place=false, active_frontier=true), rooms on layer 4
('R'), one building on layer 5 ('B'). Parents as Hydra links them: building -> room -> place ->
object. What Hydra has no attribute for (observation counts, frontier flags, the agent) rides in
node and graph metadata, which the binary form keeps. The reader is the one path every consumer
uses, for our graph and for real Hydra's (whose object names are ids, so pass its label space).
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.types import Frontier, ObjectNode, PlaceNode, RoomNode, SceneGraph
from localnav_ros.vocab import LabelSpace

OBJECTS_LAYER, PLACES_LAYER, ROOMS_LAYER, BUILDINGS_LAYER = 2, 3, 4, 5


def _spark() -> Any:
    try:
        import spark_dsg
    except ImportError as error:  # pragma: no cover - spark-dsg is a core dependency
        raise ImportError("spark_dsg is missing; install it with `pip install spark-dsg`") from error
    return spark_dsg


def to_spark_dsg(graph: SceneGraph) -> Any:
    """A spark_dsg.DynamicSceneGraph holding graph (no mesh)."""
    dsg = _spark()
    out = dsg.DynamicSceneGraph()
    sym = dsg.NodeSymbol
    for room in graph.rooms.values():
        attrs = dsg.RoomNodeAttributes()
        attrs.position = np.asarray(room.position_m, dtype=float)
        attrs.name = room.label or f"R({room.id})"
        attrs.last_update_time_ns = graph.stamp_ns
        out.add_node(ROOMS_LAYER, sym("R", room.id), attrs)
    # Places and their edges are most of the graph: each place's symbol is made once (a
    # NodeSymbol is always true, so `or` only builds one for an edge to a place not in the graph),
    # and positions go to pybind11 as tuples, which it converts to float64 as np.asarray would.
    place_symbols = {place.id: sym("p", place.id) for place in graph.places.values()}
    room_symbols = {room_id: sym("R", room_id) for room_id in graph.rooms}
    for place in graph.places.values():
        attrs = dsg.PlaceNodeAttributes()
        attrs.position = place.position_m
        attrs.distance = place.distance_m
        attrs.real_place = True
        attrs.last_update_time_ns = graph.stamp_ns
        place_symbol = place_symbols[place.id]
        out.add_node(PLACES_LAYER, place_symbol, attrs)
        if place.room_id is not None:
            out.insert_edge(room_symbols.get(place.room_id) or sym("R", place.room_id), place_symbol)
    for a, b in graph.place_edges:
        out.insert_edge(place_symbols.get(a) or sym("p", a), place_symbols.get(b) or sym("p", b))
    for a, b in graph.room_edges:
        out.insert_edge(sym("R", a), sym("R", b))
    places = sorted(graph.places.values(), key=lambda p: p.id)
    place_xy = np.array([p.position_m[:2] for p in places]).reshape(-1, 2)
    for obj in graph.objects.values():
        attrs = dsg.ObjectNodeAttributes()
        attrs.position = np.asarray(obj.position_m, dtype=float)
        low, high = np.asarray(obj.bbox_min_m, dtype=np.float32), np.asarray(obj.bbox_max_m, dtype=np.float32)
        attrs.bounding_box = dsg.BoundingBox(high - low, (high + low) / 2)
        attrs.semantic_label = max(obj.category_id, 0)
        attrs.name = obj.label
        attrs.last_update_time_ns = graph.stamp_ns
        attrs.metadata.set({
            "observations": obj.observations, "room_id": obj.room_id, "attributes": list(obj.attributes),
            # Exact box: BoundingBox keeps float32 centre and size, which round min/max.
            "bbox_min_m": list(obj.bbox_min_m), "bbox_max_m": list(obj.bbox_max_m),
            "footprint_m": [list(corner) for corner in obj.footprint_m],
        })
        out.add_node(OBJECTS_LAYER, sym("O", obj.id), attrs)
        if len(places):
            parent = places[int(np.argmin(np.linalg.norm(place_xy - obj.position_m[:2], axis=1)))]
            out.insert_edge(sym("p", parent.id), sym("O", obj.id))
    for frontier in graph.frontiers.values():
        attrs = dsg.PlaceNodeAttributes()
        attrs.position = np.asarray(frontier.position_m, dtype=float)
        attrs.real_place = False
        attrs.active_frontier = True
        attrs.num_frontier_voxels = frontier.size_voxels
        attrs.last_update_time_ns = graph.stamp_ns
        attrs.metadata.set(
            {"near_door": frontier.near_door, "near_stairs": frontier.near_stairs, "room_id": frontier.room_id}
        )
        out.add_node(PLACES_LAYER, sym("f", frontier.id), attrs)
    building = dsg.SemanticNodeAttributes()
    centres = [r.position_m for r in graph.rooms.values()] or [(0.0, 0.0, 0.0)]
    building.position = np.mean(np.asarray(centres, dtype=float), axis=0)
    building.name = "B(0)"
    out.add_node(BUILDINGS_LAYER, sym("B", 0), building)
    for room_id in graph.rooms:
        out.insert_edge(sym("B", 0), sym("R", room_id))
    out.metadata.set(
        {
            "stamp_ns": graph.stamp_ns,
            "agent_position_m": list(graph.agent_position_m) if graph.agent_position_m is not None else None,
            "current_room_id": graph.current_room_id,
        }
    )
    return out


def node_symbol_values(category: str, indices: list[int]) -> list[int]:
    """Spark-DSG NodeSymbol values (as DsgUpdate.deleted_nodes holds them) of nodes 'O'/'R'/... indices."""
    symbol = _spark().NodeSymbol
    return [int(symbol(category, int(index)).value) for index in indices]


def to_dsg_bytes(graph: SceneGraph, share: bool = False) -> bytes:
    """The hydra_msgs/DsgUpdate payload: DynamicSceneGraph.to_binary(include_mesh=False).

    share: the builder's graphs decode to themselves, orders included (tests/scene_graph/
    test_sim_graph.py), so consumers in this process that decode these bytes (from_dsg_bytes)
    get graph itself back instead of decoding a copy of it.
    """
    data = bytes(to_spark_dsg(graph).to_binary(include_mesh=False))
    if share:
        _last_shared[:] = [(data, graph)]
    return data


def from_spark_dsg(dsg_graph: Any, labelspace: LabelSpace | None = None) -> SceneGraph:
    """Our SceneGraph from a DynamicSceneGraph (ours or Hydra's); labelspace names the objects.

    Every consumer reads every update this way, so it makes few pybind11 calls, which dominate its
    cost: a node symbol is decoded once per call (edges and children repeat them), and a place's
    parent is looked up among the rooms already read before the graph is asked for it.
    """
    dsg = _spark()
    meta = dsg_graph.metadata.get() or {}
    graph = SceneGraph(stamp_ns=int(meta.get("stamp_ns") or 0))
    if meta.get("agent_position_m") is not None:
        graph.agent_position_m = tuple(float(v) for v in meta["agent_position_m"])
    graph.current_room_id = meta.get("current_room_id")
    symbols: dict[int, tuple[str, int]] = {}
    room_of_node: dict[int, int] = {}  # NodeId value -> room id, for the rooms layer's nodes

    def symbol(value: int) -> tuple[str, int]:
        """(category, index) of a NodeId value."""
        known = symbols.get(value)
        if known is None:
            decoded = dsg.NodeSymbol(value)
            known = symbols[value] = (decoded.category, int(decoded.category_id))
        return known

    def parent_of(node: Any, layer: int) -> int | None:
        if not node.has_parent():
            return None
        parent_id = node.get_parent()
        if layer == ROOMS_LAYER and parent_id in room_of_node:
            return room_of_node[parent_id]
        parent = dsg_graph.get_node(parent_id)
        return int(parent.id.category_id) if parent.layer == layer else None

    if dsg_graph.has_layer(ROOMS_LAYER):
        for node in dsg_graph.get_layer(ROOMS_LAYER).nodes:
            node_symbol = node.id
            room_id = int(node_symbol.category_id)
            room_of_node[node_symbol.value] = room_id
            place_ids = tuple(sorted(index for category, index in map(symbol, node.children()) if category == "p"))
            attrs = node.attributes
            name = attrs.name
            label = "" if name == str(node_symbol) else name
            graph.rooms[room_id] = RoomNode(id=room_id, position_m=_xyz(attrs.position), label=label, place_ids=place_ids)
        for edge in dsg_graph.get_layer(ROOMS_LAYER).edges:
            graph.room_edges.append(tuple(sorted((symbol(edge.source)[1], symbol(edge.target)[1]))))
    if dsg_graph.has_layer(PLACES_LAYER):
        layer = dsg_graph.get_layer(PLACES_LAYER)
        for node in layer.nodes:
            attrs, node_id = node.attributes, int(node.id.category_id)
            if getattr(attrs, "real_place", True):
                graph.places[node_id] = PlaceNode(
                    id=node_id, position_m=_xyz(attrs.position), room_id=parent_of(node, ROOMS_LAYER),
                    distance_m=float(getattr(attrs, "distance", 0.0)),
                )
            elif getattr(attrs, "active_frontier", False):
                info = attrs.metadata.get() or {}
                room = info["room_id"] if "room_id" in info else parent_of(node, ROOMS_LAYER)
                graph.frontiers[node_id] = Frontier(
                    id=node_id, position_m=_xyz(attrs.position), size_voxels=int(attrs.num_frontier_voxels),
                    near_door=bool(info.get("near_door", False)), near_stairs=bool(info.get("near_stairs", False)),
                    room_id=room,
                )
        for edge in layer.edges:
            (category_a, a), (category_b, b) = symbol(edge.source), symbol(edge.target)
            if a in graph.places and b in graph.places and category_a == category_b == "p":
                graph.place_edges.append((a, b))
    if dsg_graph.has_layer(OBJECTS_LAYER):
        for node in dsg_graph.get_layer(OBJECTS_LAYER).nodes:
            graph.objects[int(node.id.category_id)] = _object(node, dsg_graph, graph, labelspace)
    return graph


def _object(node: Any, dsg_graph: Any, graph: SceneGraph, labelspace: LabelSpace | None) -> ObjectNode:
    attrs = node.attributes
    info = attrs.metadata.get() or {}
    label_id = int(attrs.semantic_label)
    if labelspace is not None:
        label = labelspace.name(label_id)
    else:
        label = attrs.name if attrs.name and attrs.name != str(node.id) else f"label_{label_id}"
    room = info.get("room_id")
    if room is None and node.has_parent():
        parent = dsg_graph.get_node(node.get_parent())
        if parent.layer == ROOMS_LAYER:
            room = int(parent.id.category_id)
        elif parent.layer == PLACES_LAYER and int(parent.id.category_id) in graph.places:
            room = graph.places[int(parent.id.category_id)].room_id
    box = attrs.bounding_box
    low, high = (box.min, box.max) if box.is_valid() else (attrs.position, attrs.position)
    return ObjectNode(
        id=int(node.id.category_id),
        label=label,
        position_m=_xyz(attrs.position),
        bbox_min_m=_xyz(info.get("bbox_min_m", low)),
        bbox_max_m=_xyz(info.get("bbox_max_m", high)),
        observations=int(info.get("observations", 1)),
        room_id=room,
        category_id=label_id,
        attributes=tuple(info.get("attributes", ())),
        footprint_m=tuple((float(x), float(y)) for x, y in info.get("footprint_m", ())),
    )


def _xyz(values: Any) -> tuple[float, float, float]:
    """Three Python floats; tolist() converts exactly as float() per element would, in one call."""
    x, y, z = np.asarray(values, dtype=float).reshape(3).tolist()
    return (x, y, z)


_last_decoded: list[tuple[bytes, LabelSpace | None, SceneGraph]] = []
"""The payload decoded last in this process, with its label space and graph (from_dsg_bytes)."""
_last_shared: list[tuple[bytes, SceneGraph]] = []
"""The payload to_dsg_bytes(share=True) made last in this process, with the graph it encodes."""


def from_dsg_bytes(data: bytes, labelspace: LabelSpace | None = None) -> SceneGraph:
    """Our SceneGraph from a DsgUpdate payload (DynamicSceneGraph binary).

    In one process an update reaches several consumers (the composer and the navigator of an
    in-process graph), which decode the same payload; so the last decode is kept and handed out
    again for equal bytes and the same label space; bytes that to_dsg_bytes(share=True) made last
    give back the graph they encode (when the label space names its objects alike). The graph is
    then shared: treat it as read-only, as every consumer does (StableIds and the navigator build
    new graphs from it).
    """
    data = bytes(data)
    if _last_decoded and _last_decoded[0][1] is labelspace and _last_decoded[0][0] == data:
        return _last_decoded[0][2]
    if _last_shared and _last_shared[0][0] == data and _named_alike(_last_shared[0][1], labelspace):
        graph = _last_shared[0][1]
    else:
        graph = from_spark_dsg(_from_binary(data), labelspace)
    _last_decoded[:] = [(data, labelspace, graph)]
    return graph


def _named_alike(graph: SceneGraph, labelspace: LabelSpace | None) -> bool:
    """Whether decoding graph's payload with labelspace names its objects as graph does."""
    if labelspace is None:
        return all(obj.label and obj.label != f"O({obj.id})" and obj.category_id >= 0 for obj in graph.objects.values())
    return all(obj.category_id >= 0 and labelspace.name(obj.category_id) == obj.label for obj in graph.objects.values())


def _from_binary(data: bytes) -> Any:
    """A DynamicSceneGraph from its binary form; SceneGraphError on bytes that are none."""
    try:
        return _spark().DynamicSceneGraph.from_binary(bytes(data))
    except Exception as error:  # spark_dsg raises bare RuntimeErrors on corrupt input
        raise SceneGraphError(f"{len(data)} bytes are not a Spark-DSG binary graph: {error}") from error


def load_scene_graph(path: Path | str, labelspace: LabelSpace | None = None) -> SceneGraph:
    """Read a saved Spark-DSG graph (JSON, or binary as `save` or a DsgUpdate payload writes it)."""
    path = Path(path)
    if not path.is_file():
        raise SceneGraphError(f"scene graph file {path} does not exist; give a Spark-DSG .json or binary file")
    with _stdout_to_stderr():
        dsg_graph = _load_file(path)
    return from_spark_dsg(dsg_graph, labelspace)


def _load_file(path: Path) -> Any:
    """A DynamicSceneGraph from a file: spark_dsg's own loader, else the file as one binary payload.

    spark_dsg reads a '.json' file as JSON and nothing else, so that file's failure is said in
    JSON terms rather than as the binary reader's (or nlohmann's) complaint.
    """
    try:
        return _spark().DynamicSceneGraph.load(str(path))
    except Exception as error:  # spark_dsg raises bare RuntimeErrors on unreadable files
        if path.suffix == ".json":
            raise SceneGraphError(_json_problem(path, error)) from error
    return _from_binary(path.read_bytes())


def _json_problem(path: Path, error: Exception) -> str:
    """One line on why spark_dsg could not load a .json graph file: broken JSON, or JSON but no graph."""
    try:
        json.loads(path.read_bytes())
    except (json.JSONDecodeError, UnicodeDecodeError) as bad:
        return f"{path} is truncated or not JSON: {bad}"
    reason = str(error).splitlines()[0] if str(error) else type(error).__name__
    return f"{path} is JSON but not a Spark-DSG graph: {reason}"


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Send whatever is printed on stdout, from C++ or Python, to stderr while the block runs.

    spark_dsg prints warnings such as "Loading file with outdated encoding" on stdout, where they
    would land in the output of `localnav prompt`, whose stdout must hold the prompt alone.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
