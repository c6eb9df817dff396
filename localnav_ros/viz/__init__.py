"""Rerun logging of a running graph: camera, depth, scene graph, trajectory, prompts, decisions, commands.

`attach_rerun(runtime, "run.rrd")` taps an InProcessRuntime's topics and writes an .rrd file
(open it with `rerun run.rrd`), streams to live viewers, or both, each with the layout of
`blueprint()`; `localnav run` and `localnav replay` expose it as `--rerun FILE` and
`--rerun-connect ADDRESS` (a viewer on the operator's laptop, started there with `rerun`).
"""

from localnav_ros.viz.blueprint import blueprint
from localnav_ros.viz.errors import VizError
from localnav_ros.viz.recorder import TIMELINE, RecorderTopics, RerunRecorder, attach_rerun, viewer_url

__all__ = ["TIMELINE", "RecorderTopics", "RerunRecorder", "VizError", "attach_rerun", "blueprint", "viewer_url"]
