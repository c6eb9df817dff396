"""The RViz layout shows the builder's markers, the camera, the set-of-marks prompt image, the point
goal and tf, on topics the nodes use."""

import yaml
from declared import PROJECT_ROOT, topic_defaults


def test_the_rviz_layout_shows_markers_camera_marks_goal_and_tf_in_the_odom_frame(nodes):
    layout = yaml.safe_load((PROJECT_ROOT / "config" / "rviz" / "localnav.rviz").read_text())
    manager = layout["Visualization Manager"]
    displays = {d["Class"]: d for d in manager["Displays"]}
    images = [d["Topic"]["Value"] for d in manager["Displays"] if d["Class"] == "rviz_default_plugins/Image"]
    assert manager["Global Options"]["Fixed Frame"] == "odom"
    assert "rviz_default_plugins/TF" in displays
    topics = {cls: d["Topic"]["Value"] for cls, d in displays.items() if "Topic" in d and cls != "rviz_default_plugins/Image"}
    assert topics["rviz_default_plugins/MarkerArray"] == "/localnav/scene_graph/markers"
    assert images == ["/zed/zed_node/rgb/color/rect/image", "/localnav/prompt/image"]
    assert topics["rviz_default_plugins/Pose"] == "/localnav/point_goal"
    known = set().union(*(topic_defaults(s) for s in nodes.values()))
    assert set(topics.values()) | set(images) <= known
