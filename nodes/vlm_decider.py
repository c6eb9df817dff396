"""The VLM decider node: /localnav/prompt (localnav_msgs/Prompt) -> /localnav/decision (Decision).

Thin: declares the DeciderConfig as parameters (`backend`, `sampling.*`, `response.*`,
`llama_cpp.*`, `openai.*`, `replay.*`, plus `seed` and the topics), builds the backend once,
and answers each prompt in its callback. A decision takes seconds; computing it inside the
callback keeps the in-process executor deterministic (sim time does not advance while the
model runs, and prompts are answered in arrival order). Under rclpy the node runs in its own
process, so the wait blocks nothing but its own queue of prompts (depth `prompt_queue_depth`).
A DeciderError (prompt too long, endpoint down, unrecorded replay key) is answered with an
invalid Decision carrying the reason, so the navigator retries or falls back instead of waiting.
"""

from __future__ import annotations

from localnav_ros.adapters.prompt_io import decision_input, decision_message
from localnav_ros.decider import DeciderConfig, DeciderError, DecisionResult, make_backend, seed_for_request
from localnav_ros.runtime import Node, run_node
from localnav_ros.runtime.parameters import declare_config


class VlmDeciderNode(Node):
    """Answers prompts with the configured decider backend; counts answers and failures."""

    def __init__(self, runtime, **parameter_overrides) -> None:  # noqa: ANN001 - a runtime.Runtime
        super().__init__("vlm_decider", runtime, parameter_overrides)
        self.config = declare_config(self.declare_parameter, DeciderConfig)
        self.seed = int(self.declare_parameter("seed", 0))
        self.backend = make_backend(self.config)
        self.counts = {"valid": 0, "invalid": 0, "errors": 0}
        depth = int(self.declare_parameter("prompt_queue_depth", 5))
        self.decision_pub = self.create_publisher(
            "localnav_msgs/msg/Decision", self.declare_parameter("decision_topic", "localnav/decision"), 10
        )
        self.create_subscription(
            "localnav_msgs/msg/Prompt", self.declare_parameter("prompt_topic", "localnav/prompt"),
            self.on_prompt, depth,
        )
        self.get_logger().info(f"answering prompts with the {self.config.backend} backend")

    def on_prompt(self, msg) -> None:  # noqa: ANN001 - localnav_msgs/Prompt
        inp = decision_input(msg, seed_for_request(self.seed, msg.request_id))
        try:
            result = self.backend.decide(inp)
        except DeciderError as error:
            self.counts["errors"] += 1
            self.get_logger().error(f"request {msg.request_id!r}: {error}")
            result = DecisionResult("", "", "", False, str(error), 0, 0, 0.0, 0.0, self.config.backend)
        self.counts["valid" if result.valid else "invalid"] += 1
        self.decision_pub.publish(decision_message(result, msg, self.get_clock().now().nanoseconds))


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy."""
    run_node(VlmDeciderNode, args)


if __name__ == "__main__":
    main()
