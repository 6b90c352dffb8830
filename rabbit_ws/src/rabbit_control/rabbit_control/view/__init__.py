"""The live view (issue 14): the graph served over the Foxglove WebSocket protocol (rclpy-free core)."""
