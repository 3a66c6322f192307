"""
The ROS 2 adapter: the node, its parameters, message conversion and QoS.

The only layer that imports rclpy and the message packages; it uses :mod:`..tracking` and
:mod:`..core` and is used by :mod:`..tools`. Importing this package loads no rclpy.
"""
