"""Thin ROS 2 (Jazzy, rclpy) nodes over the rotor_rig library; each module wraps one library object."""
