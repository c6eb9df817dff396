"""Rerun logging of a running graph: camera, depth, scene graph, trajectory, prompts, decisions, commands.

`attach_rerun(runtime, "run.rrd")` taps an InProcessRuntime's topics and writes an .rrd file
(open it with `rerun run.rrd`) or streams to a live viewer; `localnav run` and `localnav replay`
expose it as `--rerun FILE`.
"""

from localnav_ros.viz.errors import VizError
from localnav_ros.viz.recorder import TIMELINE, RecorderTopics, RerunRecorder, attach_rerun

__all__ = ["TIMELINE", "RecorderTopics", "RerunRecorder", "VizError", "attach_rerun"]
