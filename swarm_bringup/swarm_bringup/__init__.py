"""Command-line tools that talk to a running system (ROS side, may import rclpy)."""
