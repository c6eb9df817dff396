"""Message <-> value conversions shared by several callers, each done once at a named edge.

`markers` draws a SceneGraph as a visualization_msgs/MarkerArray, `prompt_io` turns a Prompt
message into a DecisionInput and a DecisionResult into a Decision message, `sport_request` turns
the bridge's SportRequest into a unitree_api/Request. The core stages stay free of messages.
"""

__all__ = ["markers", "prompt_io", "sport_request"]
