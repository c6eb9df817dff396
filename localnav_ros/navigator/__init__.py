"""The navigator: turns the decider's actions into point goals, look-arounds and history lines.

Pure and ROS-free, with time passed in (`Navigator.tick(now_ns)`); the node converts messages at
the edge. It talks to the planner only through topics, so importing it loads no torch.
"""

from localnav_ros.navigator.config import NavigatorConfig, NavigatorMode
from localnav_ros.navigator.errors import NavigatorError
from localnav_ros.navigator.history import HistoryEntry, Outcome, recent_lines
from localnav_ros.navigator.navigator import Navigator

__all__ = ["HistoryEntry", "Navigator", "NavigatorConfig", "NavigatorError", "NavigatorMode", "Outcome", "recent_lines"]
