"""rosbag2 I/O: read MCAP and sqlite3 bags of any origin, write MCAP, replay into the runtime."""

from localnav_ros.bags.errors import BagError
from localnav_ros.bags.reader import BagMessage, BagSummary, TopicInfo, read_bag, storage_files, summarize
from localnav_ros.bags.replay import Recorder, ReplayResult, replay, replay_bag
from localnav_ros.bags.writer import BagWriter

__all__ = [
    "BagError",
    "BagMessage",
    "BagSummary",
    "BagWriter",
    "Recorder",
    "ReplayResult",
    "TopicInfo",
    "read_bag",
    "replay",
    "replay_bag",
    "storage_files",
    "summarize",
]
