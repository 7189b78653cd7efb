"""The paper's algebra, the vehicle model and the simulation: numpy, scipy and numba only (no rclpy)."""
