"""Counterfactual target checks: at each check, the same question about other objects, for SFT.

The teacher checks only the object it chose to stop at, and it stops at the goal, so nearly all
of its check answers are yes (98 of 98 on the ablation's 100 test episodes): a student trained
on them alone learns to say yes, and the check never turns a wrong stop down. At each check
prompt of a teacher episode, this asks the same question about up to `count` other objects of
the composer's graph at that moment (objects of the checked one's label first, then those nearest
it), as if the agent stood to that object where it stands to the checked one (the question states
the distance), and the teacher answers each by the rules it answers its own checks with: mostly
no. The questions come from a copy of the composer, so the episode's stable ids, colour votes
and everything the graph does next are as without them.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from localnav_ros.adapters.prompt_io import decision_input, decision_message, prompt_message
from localnav_ros.msgs import header
from localnav_ros.scene_graph.types import SceneGraph

__all__ = ["CheckNegatives", "counterfactual_request_id", "other_objects"]


def counterfactual_request_id(request_id: str, k: int) -> str:
    """The k-th counterfactual of a check's request id ("<task>-check<n>" -> "<task>-check<n>x<k>"), which
    names the same task and still reads as a check (navigator.types.is_check_request)."""
    return f"{request_id}x{k}"


def other_objects(graph: SceneGraph, object_id: int, count: int) -> list[int]:
    """Up to count objects of graph other than object_id: its label's first, then by distance to it."""
    checked = graph.objects[object_id]

    def key(i: int) -> tuple[bool, float, int]:
        other = graph.objects[i]
        return other.label != checked.label, math.dist(other.position_m[:2], checked.position_m[:2]), i

    return sorted((i for i in graph.objects if i != object_id), key=key)[:count]


class CheckNegatives:
    """Answers counterfactual checks beside a TaskRun's real ones (see the module docstring).

    `node` is the run's prompt composer node, set once the graph is built (a tap attaches before);
    each counterfactual's Prompt and the teacher's Decision go to sink as the real check's prompt
    arrives, so a tap attached before this one keeps them just before the real check's answer.
    """

    def __init__(self, count: int, teacher: Any, sink: Callable[[Any, Any], None]) -> None:
        self.count = count
        self.teacher = teacher
        self.sink = sink
        self.node: Any = None

    def attach(self, runtime: Any) -> None:
        """Subscribe to the prompts of an InProcessRuntime."""
        runtime.subscribe("/localnav/prompt", self._on_prompt)

    def _on_prompt(self, msg: Any) -> None:
        if not msg.check or self.node is None or len(msg.valid_object_ids) != 1:
            return  # a decision, or a check of an object the graph no longer holds
        node = self.node
        graph = node.graph
        if graph.agent_position_m is None and node.agent_position_m is not None:
            graph = replace(graph, agent_position_m=node.agent_position_m)  # as the node's on_request does
        stable, _ = copy.deepcopy(node.composer).update_graph(graph)
        checked = stable.objects.get(int(msg.valid_object_ids[0]))
        if checked is None or graph.agent_position_m is None:
            return
        offset = np.asarray(graph.agent_position_m, dtype=float) - np.asarray(checked.position_m, dtype=float)
        for k, other_id in enumerate(other_objects(stable, checked.id, self.count)):
            moved = tuple(float(v) for v in np.asarray(stable.objects[other_id].position_m, dtype=float) + offset)
            prompt = copy.deepcopy(node.composer).compose_check(replace(graph, agent_position_m=moved), msg.goal_text,
                                                               other_id, frame=node.frames.latest())
            prompt_msg = prompt_message(prompt, header(0, msg.header.frame_id),
                                        counterfactual_request_id(msg.request_id, k), msg.task_id, True)
            result = self.teacher.decide(decision_input(prompt_msg, seed=0))
            self.sink(prompt_msg, decision_message(result, prompt_msg, 0))
