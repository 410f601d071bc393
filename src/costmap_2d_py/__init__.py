"""costmap_2d_py: a Python + numba drop-in replacement for ROS 1 costmap_2d.

Submodules are imported on demand (``from costmap_2d_py import host``); this
file imports none of them, so that the ROS-free core stays ROS-free and the
generated ``msg`` / ``cfg`` modules merge into the package in a catkin devel
space.
"""

__version__ = "0.1.0"
