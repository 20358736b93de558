"""jointdep_node: the rclpy plumbing every jointdep node and verb shares (start-up, parameters, QoS, processes)."""
