# A whole costmap with its exact costs: nav2_msgs/Costmap in ROS 1 form.
# data holds size_x * size_y uint8 costs, row-major, row 0 at the origin
# (0 FREE_SPACE ... 253 INSCRIBED, 254 LETHAL, 255 NO_INFORMATION).
std_msgs/Header header
costmap_2d_py/CostmapMetaData metadata
uint8[] data
