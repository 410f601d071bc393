# What a costmap filter needs to read its filter mask: the filter's type, the
# topic of the mask (nav_msgs/OccupancyGrid) and the linear map from mask
# values to filter values. The fields of nav2_msgs/CostmapFilterInfo, in ROS 1
# form; the constants are nav2_costmap_2d's filter types (filter_values.hpp).
uint8 KEEPOUT_FILTER=0
uint8 SPEED_FILTER_PERCENT=1
uint8 SPEED_FILTER_ABSOLUTE=2
uint8 BINARY_FILTER=3

std_msgs/Header header
# one of the constants above
uint8 type
# the topic the filter mask is published on (latched)
string filter_mask_topic
# filter value = mask value * multiplier + base
float32 base
float32 multiplier
