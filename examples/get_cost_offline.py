#!/usr/bin/python3
"""The cost at a world point from a static map and inflation, offline: no ROS master, no rospy.

A 4 m x 2 m map (0.1 m cells) with a wall at x = 2.0 .. 2.1 m goes through a
StaticLayer and an InflationLayer held by a LayeredCostmap, on an InMemoryHost
(parameters in a dict, the map handed over on its in-memory bus). Prints the
cost (0..255) of the cell holding the point (2.45, 1.05).
"""
from types import SimpleNamespace as Msg

import numpy as np

from costmap_2d_py.footprint import make_footprint_from_radius
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.layered_costmap import LayeredCostmap
from costmap_2d_py.layers.inflation_layer import InflationLayer
from costmap_2d_py.layers.static_layer import StaticLayer

params = {"costmap_node": {"costmap": {"inflation_layer": {"inflation_radius": 0.6, "cost_scaling_factor": 3.0}}}}
host = InMemoryHost("/", params=params)  # "/" is the node's namespace: "map" resolves to /map
layered = LayeredCostmap("map", rolling_window=False, track_unknown=True)
for name, layer in (("static_layer", StaticLayer()), ("inflation_layer", InflationLayer())):
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/" + name, host.child("/costmap_node/costmap/" + name), host)
layered.set_footprint(make_footprint_from_radius(0.2))  # a round robot of radius 0.2 m (a 16-gon)

cells = np.zeros((20, 40), dtype=np.int8)  # occupancy values, row 0 at the map origin
cells[:, 20] = 100  # the wall: lethal
grid = Msg(header=Msg(frame_id="map", stamp=0.0),
           info=Msg(width=40, height=20, resolution=0.1,
                    origin=Msg(position=Msg(x=0.0, y=0.0, z=0.0), orientation=Msg(x=0.0, y=0.0, z=0.0, w=1.0))),
           data=cells.ravel())
host.publish("/map", grid, latch=True)

layered.update_map(0.0, 0.0, 0.0)  # one update cycle with the robot at (0, 0), yaw 0
costmap = layered.get_costmap()
wx, wy = 2.45, 1.05  # metres in the global frame, "map"
mx, my = costmap.world_to_map(wx, wy)  # None outside the grid
print("cost at (%g, %g), cell (%d, %d): %d" % (wx, wy, mx, my, costmap.get_cost(mx, my)))
