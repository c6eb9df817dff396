"""The node executables: one thin rclpy-shaped node per file, its console script named like it
(`ros2 run localnav_ros <node>`)."""
