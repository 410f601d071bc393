"""Costmap layers: static, obstacle, voxel, inflation (no ROS imports)."""
