"""Thin rclpy nodes and the one module for frames and message conversion."""
