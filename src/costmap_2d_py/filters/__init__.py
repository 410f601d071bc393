"""Costmap filters: layers that read a filter mask (nav_msgs/OccupancyGrid) and its info message (Nav2's costmap_filters)."""
