"""Set-of-marks prompts for the VLM decider: text, marked images, panorama, stable ids, history.

The entry point is Composer.compose(graph, goal, history, frame, panorama_frames), which returns
a ComposedPrompt. The pieces it uses (prompt_text, set_of_marks, stitch_panorama, StableIds, the
token counters, the FrameBuffer that pairs camera streams for the node) are public for tests, tools and the benchmark.
"""

from localnav_ros.prompting.colours import UNSURE, ColourConfig, goal_colour
from localnav_ros.prompting.composer import ComposedPrompt, Composer, ComposerConfig, agent_room
from localnav_ros.prompting.errors import PromptError
from localnav_ros.prompting.frame_buffer import FrameBuffer, FrameBufferConfig
from localnav_ros.prompting.marks import CameraFrame, Mark, MarksConfig, project, room_colour, set_of_marks
from localnav_ros.prompting.panorama import Panorama, PanoramaConfig, camera_yaw_rad, order_views, stitch_panorama
from localnav_ros.prompting.stable_ids import IdMapping, StableIds, StableIdsConfig
from localnav_ros.prompting.text import (
    ImageSummary,
    PromptText,
    SectionOrder,
    TextConfig,
    object_token,
    prompt_text,
    room_token,
)
from localnav_ros.prompting.tokens import LlamaTokenCounter, TokenCounter, estimate_tokens, smollm2_gguf_path
from localnav_ros.prompting.wording import WORDINGS, PromptStyle, Wording, parse_style

__all__ = [
    "UNSURE",
    "WORDINGS",
    "CameraFrame",
    "ColourConfig",
    "ComposedPrompt",
    "Composer",
    "ComposerConfig",
    "FrameBuffer",
    "FrameBufferConfig",
    "IdMapping",
    "ImageSummary",
    "LlamaTokenCounter",
    "Mark",
    "MarksConfig",
    "Panorama",
    "PanoramaConfig",
    "PromptError",
    "PromptStyle",
    "PromptText",
    "SectionOrder",
    "StableIds",
    "StableIdsConfig",
    "TextConfig",
    "TokenCounter",
    "Wording",
    "agent_room",
    "camera_yaw_rad",
    "estimate_tokens",
    "goal_colour",
    "object_token",
    "order_views",
    "parse_style",
    "project",
    "prompt_text",
    "room_colour",
    "room_token",
    "set_of_marks",
    "smollm2_gguf_path",
    "stitch_panorama",
]
