"""Tools users run offline or beside the node (no ROS imports here; their ROS I/O lives in costmap_2d_py.ros)."""
