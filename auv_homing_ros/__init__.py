"""auv_homing_ros: sensor-based homing of an underactuated AUV onto an acoustic pinger (ROS 2 Jazzy).

``auv_homing_ros.core`` holds the paper's algebra, the vehicle model and the simulation (numpy,
scipy and numba only, no rclpy); ``auv_homing_ros.ros`` the thin rclpy nodes; ``auv_homing_ros.log``
MCAP recording, replay and offline re-run; ``auv_homing_ros.commands`` the ``auv-homing`` command.
"""

__version__ = "0.1.0"
