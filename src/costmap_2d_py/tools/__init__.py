"""What users run offline or beside the node: replay (a costmap over a bag), render (a grid as a PNG), markers (voxels as RViz cubes), voxel clouds (voxels as PointClouds).

Nothing in the library imports this package. The tools compute here; their
ROS side (reading bags, building messages, a node's topics) is in the ROS
shell (ros/bag_io.py, ros/replay_host.py, ros/markers_io.py, ros/grid_topic.py,
ros/voxel_cloud_io.py).
"""
