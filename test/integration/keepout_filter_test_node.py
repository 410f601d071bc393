#!/usr/bin/python3
"""rostest node for keepout_filter.test: the keepout zone in the grid the node publishes, cell by cell.

The expected grid is Nav2's KeepoutFilter::process written out here: in the
same frame the master window is cut to [cell of the mask origin + half a
mask cell, cell of the mask's far corner + half a mask cell); each master
cell centre then looks up its mask cell (worldToMap), whose value v (-1
skipped) becomes the cost round(v * 254 / 100) when larger than the cell's.
The map and mask geometry come as float32 on the wire and are used so.
Costs go out through costmap_2d's translation table (254 -> 100, 127 -> 49).
"""

import math
import unittest

import numpy as np
import rospy
import rostest
from costmap_2d_py.msg import CostmapFilterInfo
from nav_msgs.msg import OccupancyGrid

from nav2_layers_helpers import GridListener, describe_difference, filter_info, latched, occupancy_grid

PKG = "costmap_2d_py"
F32 = lambda v: float(np.float32(v))  # noqa: E731
MAP_SIZE, MAP_RESOLUTION = 20, 0.1
MASK_RESOLUTION, MASK_ORIGIN = 0.2, (0.4, 0.2)
MASK = np.array([
    [0, 0, 100, 100, 0],
    [0, 100, 100, 100, -1],
    [50, 0, 0, 100, 100],
    [0, 0, 0, 0, 100],
], dtype=np.int8)


def translate(cost):
    return {0: 0, 253: 99, 254: 100, 255: -1}.get(cost, 1 + (97 * (cost - 1)) // 251 if 0 < cost < 253 else cost)


def expected_grid():
    res, mres = F32(MAP_RESOLUTION), F32(MASK_RESOLUTION)
    mox, moy = MASK_ORIGIN  # float64 on the wire
    mask_h, mask_w = MASK.shape
    half = 0.5 * mres
    x0, y0 = int((mox + half) / res), int((moy + half) / res)
    x1 = int((mox + mask_w * mres + half) / res)
    y1 = int((moy + mask_h * mres + half) / res)
    x0, y0, x1, y1 = max(0, x0), max(0, y0), min(MAP_SIZE, x1), min(MAP_SIZE, y1)
    costs = np.zeros((MAP_SIZE, MAP_SIZE), dtype=np.int64)
    for i in range(x0, x1):
        for j in range(y0, y1):
            wx, wy = (i + 0.5) * res, (j + 0.5) * res
            if wx < mox or wy < moy:
                continue
            mx, my = int((wx - mox) / mres), int((wy - moy) / mres)
            if mx >= mask_w or my >= mask_h or MASK[my, mx] == -1:
                continue
            cost = int(math.floor(int(MASK[my, mx]) * 254.0 / 100.0 + 0.5))
            if cost > costs[j, i]:
                costs[j, i] = cost
    return np.vectorize(translate)(costs).astype(np.int8)


class KeepoutFilterTest(unittest.TestCase):
    def test_keepout_zone_in_the_published_grid(self):
        expected = expected_grid()
        # the zone is there and holds both lethal and the scaled 50 -> 127 -> 49
        self.assertEqual(sorted(set(expected.reshape(-1).tolist())), [0, 49, 100])
        listener = GridListener()
        info_pub = latched("/costmap_filter_info", CostmapFilterInfo, filter_info(0, "/keepout_mask"))
        mask_pub = latched("/keepout_mask", OccupancyGrid, occupancy_grid(MASK, MASK_RESOLUTION, MASK_ORIGIN))
        free_map = occupancy_grid(np.zeros((MAP_SIZE, MAP_SIZE), dtype=np.int8), MAP_RESOLUTION)
        map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        # the filter gets no bounds of its own: a map (re)published rewrites
        # the whole window, and with it the zone once the mask has arrived
        ok, got = listener.wait_for(expected, timeout=90.0, poke=lambda: map_pub.publish(free_map), poke_period=2.0)
        self.assertTrue(ok, describe_difference(got, expected))
        for pub in (info_pub, mask_pub, map_pub):
            pub.unregister()


if __name__ == "__main__":
    rospy.init_node("keepout_filter_test")
    rostest.rosrun(PKG, "keepout_filter", KeepoutFilterTest)
