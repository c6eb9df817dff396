"""A composed prompt to the Prompt message, a Prompt message to a DecisionInput, and a
DecisionResult back to the Decision message.

The composer and decider nodes and anything else that writes or answers /localnav/prompt (the
E-RLVR environment, the counterfactual checks of teacher traces) build the same messages from these.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from localnav_ros.decider.types import DecisionInput, DecisionResult
from localnav_ros.msgs import header, image_to_rgb, make, numpy_to_image

__all__ = ["decision_input", "decision_message", "prompt_message"]


def _image_or_none(msg: Any) -> Any:
    """An RGB array, or None for the empty image a prompt carries when it has none."""
    return image_to_rgb(msg) if int(msg.width) and int(msg.height) else None


def prompt_message(prompt: Any, stamp: Any, request_id: str, task_id: str, check: bool) -> Any:
    """The localnav_msgs/Prompt of a ComposedPrompt, stamped with the std_msgs/Header stamp; an image
    the prompt lacks is the empty Image."""
    images = {name: numpy_to_image(array, "rgb8", stamp) if array is not None else make("sensor_msgs/msg/Image")
              for name, array in (("image", prompt.image), ("panorama", prompt.panorama))}
    return make(
        "localnav_msgs/msg/Prompt", header=stamp, request_id=request_id, task_id=task_id, goal_text=prompt.goal,
        style=prompt.style.value, text=prompt.text, **images,
        valid_object_ids=np.asarray(prompt.valid_object_ids, dtype=np.uint32),
        valid_room_ids=np.asarray(prompt.valid_room_ids, dtype=np.uint32), check=check,
    )


def decision_input(prompt: Any, seed: int) -> DecisionInput:
    """The DecisionInput of a localnav_msgs/Prompt, sampled with seed."""
    return DecisionInput(
        text=prompt.text,
        valid_object_ids=frozenset(int(i) for i in prompt.valid_object_ids),
        valid_room_ids=frozenset(int(i) for i in prompt.valid_room_ids),
        request_id=prompt.request_id,
        seed=seed,
        image_rgb=_image_or_none(prompt.image),
        panorama_rgb=_image_or_none(prompt.panorama),
        check=bool(prompt.check),
    )


def decision_message(result: DecisionResult, prompt: Any, stamp_ns: int) -> Any:
    """The localnav_msgs/Decision that answers prompt with result, stamped stamp_ns."""
    return make(
        "localnav_msgs/msg/Decision",
        header=header(stamp_ns, prompt.header.frame_id),
        request_id=prompt.request_id,
        raw_text=result.raw_text,
        action=result.action,
        argument=result.argument,
        valid=result.valid,
        invalid_reason=result.invalid_reason,
        prompt_tokens=result.prompt_tokens,
        generated_tokens=result.generated_tokens,
        prompt_seconds=result.prompt_seconds,
        generation_seconds=result.generation_seconds,
        backend=result.backend,
    )
