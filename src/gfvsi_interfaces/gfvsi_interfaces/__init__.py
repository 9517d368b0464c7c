"""The gfvsi graph's interface.

Names, labels and typed records (:mod:`.schema`, ROS-free) and their codec and QoS (:mod:`.wire`, rclpy).
"""
