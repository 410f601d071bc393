# The geometry and times of a costmap: nav2_msgs/CostmapMetaData in ROS 1 form.
# When the map (its size, resolution or origin) last changed.
time map_load_time
# When these costs were computed (the update cycle's time).
time update_time
# The layer these costs come from: "master" for the combined grid (Nav2's name).
string layer
# Size of one cell, metres.
float32 resolution
# Width and height of the grid, cells.
uint32 size_x
uint32 size_y
# World pose of the corner of cell (0, 0), in the header's frame.
geometry_msgs/Pose origin
