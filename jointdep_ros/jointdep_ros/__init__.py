"""jointdep_ros: the rclpy nodes of jointdep, the bag tools and the jointdep command."""
