"""The node graph by name: which node classes make up a run, built on one runtime.

Node modules are imported only when their node is asked for (the decider pulls in llama.cpp,
the planner torch), so a replay of the builder alone stays light.
"""

from __future__ import annotations

import importlib
from typing import Any

NODE_CLASSES = {
    "image_republisher": "nodes.image_republisher:ImageRepublisherNode",
    "scene_graph_builder": "nodes.scene_graph_builder:SceneGraphBuilderNode",
    "prompt_composer": "nodes.prompt_composer:PromptComposerNode",
    "vlm_decider": "nodes.vlm_decider:VlmDeciderNode",
    "navigator": "nodes.navigator:NavigatorNode",
    "sru_planner": "nodes.sru_planner:SruPlannerNode",
    "a2_bridge": "nodes.a2_bridge:A2BridgeNode",
}
"""Node name -> 'module:Class' of every node a replay or run can start."""

REPLAY_NODES = ("image_republisher", "scene_graph_builder", "prompt_composer", "vlm_decider", "navigator")


def node_class(name: str) -> type:
    """The class of a node by name; raises ValueError listing the names that exist."""
    if name not in NODE_CLASSES:
        raise ValueError(f"no node {name!r}; choose from {sorted(NODE_CLASSES)}")
    module, cls = NODE_CLASSES[name].split(":")
    return getattr(importlib.import_module(module), cls)


def build_nodes(runtime: Any, names: tuple[str, ...] | list[str], overrides: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """Construct the named nodes on runtime, in order, each with its parameter overrides."""
    overrides = overrides or {}
    return {name: node_class(name)(runtime, **overrides.get(name, {})) for name in names}
