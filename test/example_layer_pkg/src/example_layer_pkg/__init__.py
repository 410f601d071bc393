"""example_layer_pkg: an example third-party costmap_2d_py layer (see marker_layer)."""
