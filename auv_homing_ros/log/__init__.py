"""MCAP logs: rosbag2-compatible schemas, writing, reading, recovery, replay timing and re-runs."""
