"""The node executables: one thin rclpy-shaped node per file (console scripts localnav-<node>)."""
