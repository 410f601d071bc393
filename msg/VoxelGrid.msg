# A voxel grid as costmap_2d publishes it: one uint32 per (x, y) column,
# each bit of which is one z cell (the encoding is voxel_grid's).
std_msgs/Header header
uint32[] data
# World position of cell (0, 0, 0) and the size of one cell, in metres.
geometry_msgs/Point32 origin
geometry_msgs/Vector3 resolutions
# Dimensions of the grid in cells.
uint32 size_x
uint32 size_y
uint32 size_z
