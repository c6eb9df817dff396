"""What runs the node graph as a whole: closed-loop runs in the simulator, scripted recordings,
bag replays, and the digest the bag-regression suite compares.

`runner` (TaskRun, run_tasks) drives the graph in the simulator, `scenarios` names the scripted
runs, `recording` records them to bags, `replay` replays a bag through the nodes, `regression`
writes and compares the expected-output digest.
"""

__all__ = ["recording", "regression", "replay", "runner", "scenarios"]
