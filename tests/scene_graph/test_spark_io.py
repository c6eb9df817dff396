"""Spark-DSG interop: our graph through the DsgUpdate payload and back, and real Hydra's graph read."""

from collections import Counter

import pytest
import spark_dsg

from localnav_ros.scene_graph import (
    Frontier,
    ObjectNode,
    PlaceNode,
    RoomNode,
    SceneGraph,
    SceneGraphError,
    from_dsg_bytes,
    load_scene_graph,
    to_dsg_bytes,
    to_spark_dsg,
)
from localnav_ros.vocab import load_labelspace


def small_graph() -> SceneGraph:
    graph = SceneGraph(stamp_ns=42, agent_position_m=(0.5, 0.0, 0.9), current_room_id=7)
    graph.places = {1 << 40: PlaceNode(1 << 40, (0.0, 0.0, 0.0), room_id=7, distance_m=0.5),
                    (1 << 40) + 8: PlaceNode((1 << 40) + 8, (0.3, 0.0, 0.0), room_id=7, distance_m=0.75)}
    graph.place_edges = [(1 << 40, (1 << 40) + 8)]
    graph.rooms = {7: RoomNode(7, (0.15, 0.0, 0.0), "", tuple(sorted(graph.places)))}
    graph.objects = {3: ObjectNode(3, "chair", (0.5, 0.25, 0.5), (0.25, 0.0, 0.0), (0.75, 0.5, 1.0),
                                   observations=9, room_id=7, category_id=3,
                                   footprint_m=((0.25, 0.25), (0.5, 0.0), (0.75, 0.25), (0.5, 0.5)))}
    graph.frontiers = {11: Frontier(11, (2.0, 0.0, 0.75), 120, near_door=True, near_stairs=False, room_id=7)}
    return graph


def test_dsg_update_payload_round_trips_the_graph():
    graph = small_graph()
    back = from_dsg_bytes(to_dsg_bytes(graph), load_labelspace())
    assert back == graph


def test_consumers_of_one_update_share_its_decode_and_other_payloads_decode_afresh():
    payload, labels = to_dsg_bytes(small_graph()), load_labelspace()
    first = from_dsg_bytes(payload, labels)
    assert from_dsg_bytes(bytearray(payload), labels) is first  # equal bytes, the same label space
    assert from_dsg_bytes(payload) is not first and from_dsg_bytes(payload).objects[3].label == "chair"
    moved = small_graph()
    moved.agent_position_m = (1.0, 0.0, 0.9)
    assert from_dsg_bytes(to_dsg_bytes(moved), labels).agent_position_m == (1.0, 0.0, 0.9)


def test_the_payload_has_hydras_layers_and_symbols():
    dsg = spark_dsg.DynamicSceneGraph.from_binary(to_dsg_bytes(small_graph()))
    counts = Counter((layer.id, node.id.category) for layer in dsg.layers for node in layer.nodes)
    assert counts == {(2, "O"): 1, (3, "p"): 2, (3, "f"): 1, (4, "R"): 1, (5, "B"): 1}
    frontier = dsg.get_node(spark_dsg.NodeSymbol("f", 11)).attributes
    assert (frontier.real_place, frontier.active_frontier, frontier.num_frontier_voxels) == (False, True, 120)
    chair = dsg.get_node(spark_dsg.NodeSymbol("O", 3))
    assert spark_dsg.NodeSymbol(chair.get_parent()).category == "p"


def test_a_saved_json_graph_reads_back(tmp_path):
    path = tmp_path / "graph.json"
    to_spark_dsg(small_graph()).save(str(path))
    assert load_scene_graph(path) == small_graph()


def test_hydras_apartment_graph_reads_into_the_scene_graph(realdata):
    folder = realdata / "spark_dsg"
    graph = load_scene_graph(folder / "apartment_dsg.json", load_labelspace(folder / "uhumans2_apartment_label_space.yaml"))
    assert (len(graph.objects), len(graph.rooms), len(graph.places)) == (7, 1, 185)
    assert Counter(o.label for o in graph.objects.values()) == {"chair": 3, "lamp": 2, "table": 2}
    assert sum(p.room_id == 0 for p in graph.places.values()) == len(graph.rooms[0].place_ids) == 135
    assert all(o.bbox_min_m[k] <= o.position_m[k] <= o.bbox_max_m[k] for o in graph.objects.values() for k in range(3))


def test_bytes_that_are_no_graph_raise():
    with pytest.raises(SceneGraphError, match="not a Spark-DSG binary graph"):
        from_dsg_bytes(b"\x00\x01garbage")


def test_a_missing_graph_file_raises_naming_it(tmp_path):
    with pytest.raises(SceneGraphError, match="nope.json does not exist"):
        load_scene_graph(tmp_path / "nope.json")



def test_a_truncated_json_graph_file_is_reported_as_truncated_on_one_line(realdata, tmp_path):
    text = (realdata / "spark_dsg" / "apartment_dsg.json").read_bytes()
    path = tmp_path / "cut.json"
    path.write_bytes(text[: len(text) // 2])
    with pytest.raises(SceneGraphError, match=r"cut\.json is truncated or not JSON: ") as caught:
        load_scene_graph(path)
    assert "\n" not in str(caught.value) and "json.exception" not in str(caught.value)


def test_loading_a_graph_prints_spark_dsgs_warnings_on_stderr_not_stdout(realdata, capfd):
    load_scene_graph(realdata / "spark_dsg" / "apartment_dsg.json")
    out, err = capfd.readouterr()
    assert out == ""
    assert "outdated encoding" in err
