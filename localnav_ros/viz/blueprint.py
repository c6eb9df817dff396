"""The viewer layout sent with every recording, so a file or a live stream opens arranged for reading
a run: what the robot sees, what the decider was shown, the scene graph it chose from, and its answer.

Left: the camera (colour with the semantic labels over it; depth in a tab), below it the prompt's
set-of-marks image and panorama. Middle: the 3D scene graph with the trajectory and the goals.
Right: the prompt and the model's response as text, the decision and operator log, and cmd_vel.
Origins are the entity paths of localnav_ros.viz.entities.
"""

from __future__ import annotations

import rerun.blueprint as rrb


def blueprint() -> rrb.Blueprint:
    """The layout of the module docstring."""
    camera = rrb.Tabs(rrb.Spatial2DView(name="camera", origin="camera", contents=["$origin/rgb", "$origin/semantics"]),
                      rrb.Spatial2DView(name="depth", origin="camera/depth"))
    prompt_images = rrb.Horizontal(rrb.Spatial2DView(name="set-of-marks", origin="prompt/image"),
                                   rrb.Spatial2DView(name="panorama", origin="prompt/panorama"))
    text = rrb.Vertical(rrb.TextDocumentView(name="prompt", origin="text/prompt"),
                        rrb.TextDocumentView(name="response", origin="text/response"),
                        rrb.TextLogView(name="decisions", origin="text"),
                        rrb.TimeSeriesView(name="cmd_vel", origin="commands/cmd_vel"),
                        row_shares=[3, 2, 2, 2])
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(camera, prompt_images),
                                        rrb.Spatial3DView(name="scene graph", origin="world"),
                                        text, column_shares=[2, 3, 2]))
