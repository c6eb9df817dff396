"""The chat messages a decision sends: the prompt text and its images as data URLs.

Both the OpenAI endpoint and llama.cpp's multimodal handler take OpenAI-format content
parts, so the one builder serves both; images are PNG (lossless, so the set-of-marks ids
drawn on the frame stay legible).
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np

from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.types import DecisionInput

__all__ = ["build_messages", "image_data_url"]


def image_data_url(image_rgb: np.ndarray) -> str:
    """A PNG data URL of an HxWx3 uint8 RGB image.

    Raises:
        DeciderError: for any other shape or dtype.
    """
    import cv2  # lazy: only image prompts need it

    if image_rgb.ndim != 3 or image_rgb.shape[2] != 3 or image_rgb.dtype != np.uint8:
        raise DeciderError(
            f"image of shape {image_rgb.shape} and dtype {image_rgb.dtype} is not HxWx3 uint8 "
            "RGB; convert it with localnav_ros.msgs.image_to_numpy first"
        )
    ok, png = cv2.imencode(".png", np.ascontiguousarray(image_rgb[:, :, ::-1]))
    if not ok:
        raise DeciderError(f"PNG encoding failed for an image of shape {image_rgb.shape}")
    return "data:image/png;base64," + base64.b64encode(png.tobytes()).decode("ascii")


def build_messages(inp: DecisionInput, with_images: bool) -> list[dict[str, Any]]:
    """One user message: the images (set-of-marks frame, then panorama) then the text.

    Args:
        inp: The decision input.
        with_images: Attach the images (only for a model that can see them).
    """
    images = inp.images_rgb() if with_images else []
    if not images:
        return [{"role": "user", "content": inp.text}]
    parts: list[dict[str, Any]] = [
        {"type": "image_url", "image_url": {"url": image_data_url(image)}} for image in images
    ]
    parts.append({"type": "text", "text": inp.text})
    return [{"role": "user", "content": parts}]
