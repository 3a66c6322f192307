"""
The node's logic in plain Python: tracks, input checks, alerts, diagnostics content.

No rclpy and no message package here (a test fails otherwise): everything is unit-tested
without a ROS graph. Imports go to :mod:`drone_risk_ros.core` only, through its public face.
"""
