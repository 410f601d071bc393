#!/usr/bin/python3
"""rostest node for demo_smoke.test: the demo graph (map publisher, simulated robot, two costmaps) seen from outside.

The expected global costmap is derived here from the bundled map alone:
every wall cell lethal (100); a free cell within the inscribed radius of a
wall (0.2 m footprint + 0.01 m padding) inscribed (99) or lethal; one within
the inflation radius (0.75 m) of a wall some cost (1..100); one farther than
0.9 m from any wall (and from the obstacles sim_robot adds, which the laser
may have marked) free; an unknown cell farther than 0.3 m from any wall
unknown (-1; the inflation only fills unknown cells with inscribed costs).
"""

import math
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PolygonStamped
from nav_msgs.msg import OccupancyGrid
from rospy.numpy_msg import numpy_msg

from costmap_2d_py.map_io import load_map
from costmap_2d_py.ros.conversions import voxel_grid_class

PKG = "costmap_2d_py"
NS = "/costmap_node/"
WAIT_S = 180.0  # wall seconds for a first message (a cold start compiles the kernels)
INSCRIBED_M = 0.21
INFLATION_M = 0.75


def grid_array(msg):
    return np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)


def distance_to(mask, max_cells):
    """Euclidean distance in cells from every cell to the nearest True cell
    of `mask`, exact up to max_cells (inf beyond), by shifting the mask."""
    h, w = mask.shape
    pad = np.zeros((h + 2 * max_cells, w + 2 * max_cells), dtype=bool)
    pad[max_cells:max_cells + h, max_cells:max_cells + w] = mask
    best = np.full(mask.shape, np.inf)
    for dy in range(-max_cells, max_cells + 1):
        for dx in range(-max_cells, max_cells + 1):
            d = math.hypot(dx, dy)
            if d > max_cells:
                continue
            shifted = pad[max_cells + dy:max_cells + dy + h, max_cells + dx:max_cells + dx + w]
            best[shifted & (best > d)] = d
    return best


class DemoSmoke(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("demo_smoke_test")
        cls.expected_map = load_map(rospy.get_param("~map_file"))
        # the global costmap's keepout zone (demo.launch's keepout mask)
        cls.keepout = load_map(rospy.get_param("~keepout_mask_file")).data == 100
        cls.local_grids = []
        cls.footprints = {"global_costmap": [], "local_costmap": []}
        cls.lock = threading.Lock()
        rospy.Subscriber(NS + "local_costmap/costmap", numpy_msg(OccupancyGrid), cls.on_local, queue_size=20)
        for name in cls.footprints:
            rospy.Subscriber(NS + name + "/footprint", PolygonStamped, cls.on_footprint, callback_args=name,
                             queue_size=50)

    @classmethod
    def on_local(cls, msg):
        with cls.lock:
            cls.local_grids.append(msg)

    @classmethod
    def on_footprint(cls, msg, name):
        with cls.lock:
            cls.footprints[name].append(msg)

    def wait_for_cycles(self, name, count):
        """Until `name` has run `count` update cycles (one footprint each)."""
        deadline = time.monotonic() + WAIT_S
        while True:
            with self.lock:
                if len(self.footprints[name]) >= count:
                    return
            self.assertLess(time.monotonic(), deadline, "%s ran fewer than %d update cycles" % (name, count))
            time.sleep(0.05)

    def wait(self, topic, cls):
        try:
            return rospy.wait_for_message(topic, cls, timeout=WAIT_S)
        except rospy.ROSException:
            self.fail("nothing on %s within %.0f s" % (topic, WAIT_S))

    def test_1_map_is_the_bundled_map(self):
        msg = self.wait("/map", numpy_msg(OccupancyGrid))
        expected = self.expected_map
        self.assertEqual((msg.info.width, msg.info.height), (400, 300))
        self.assertEqual((msg.info.width, msg.info.height), (expected.width, expected.height))
        self.assertAlmostEqual(msg.info.resolution, 0.05, places=6)
        self.assertEqual((msg.info.origin.position.x, msg.info.origin.position.y), (-10.0, -7.5))
        self.assertEqual(msg.header.frame_id, "map")
        np.testing.assert_array_equal(grid_array(msg), expected.data)

    def test_2_global_costmap_is_the_map_inflated(self):
        # a few update cycles in (the map is latched: it is in by then), a new subscriber gets the grid
        self.wait_for_cycles("global_costmap", 3)
        msg = self.wait(NS + "global_costmap/costmap", numpy_msg(OccupancyGrid))
        grid = grid_array(msg)
        walls = self.expected_map.data == 100
        unknown = self.expected_map.data == -1
        self.assertEqual(grid.shape, walls.shape)
        self.assertEqual(msg.header.frame_id, "map")
        self.assertEqual((msg.info.origin.position.x, msg.info.origin.position.y), (-10.0, -7.5))

        # walls: every one lethal; the laser adds a few lethal cells of its own at most
        self.assertTrue((grid[walls] == 100).all(), "map walls not lethal: %d" % int((grid[walls] != 100).sum()))
        # the keepout zone is lethal too (the KeepoutFilter), and counts as a wall below
        self.assertTrue(self.keepout.any())
        self.assertTrue((grid[self.keepout] == 100).all(),
                        "keepout zone not lethal: %d" % int((grid[self.keepout] != 100).sum()))
        walls = walls | self.keepout
        lethal = int((grid == 100).sum())
        self.assertGreaterEqual(lethal, int(walls.sum()))
        self.assertLess(lethal, int(walls.sum()) * 1.25)

        dist_m = distance_to(walls, 20) * 0.05
        free = (self.expected_map.data == 0) & ~self.keepout
        inscribed = free & (dist_m <= INSCRIBED_M)
        self.assertTrue(inscribed.any())
        self.assertTrue(np.isin(grid[inscribed], (99, 100)).all())
        band = free & (dist_m > INSCRIBED_M) & (dist_m <= INFLATION_M)
        self.assertTrue(((grid[band] >= 1) & (grid[band] <= 100)).all())
        graded = grid[band]
        # a gradient: many different costs, falling with the distance
        self.assertGreater(len(np.unique(graded[graded < 99])), 20)
        near = free & (dist_m > 0.25) & (dist_m <= 0.3)
        far = free & (dist_m > 0.6) & (dist_m <= 0.7)
        self.assertGreater(np.median(grid[near].astype(int)), np.median(grid[far].astype(int)))

        obstacles = rospy.get_param("/sim_robot/obstacles")
        ys, xs = np.mgrid[0:grid.shape[0], 0:grid.shape[1]]
        wx, wy = -10.0 + (xs + 0.5) * 0.05, -7.5 + (ys + 0.5) * 0.05
        away = np.ones(grid.shape, dtype=bool)
        for ob in obstacles:
            extent = max(ob.get("size_x", 0.0), ob.get("size_y", 0.0), 2 * ob.get("radius", 0.0)) / 2
            away &= np.hypot(wx - ob["x"], wy - ob["y"]) > extent + INFLATION_M + 0.2
        clear = free & (dist_m > 0.9) & away
        self.assertTrue(clear.any())
        self.assertTrue((grid[clear] == 0).all(), "cost in open space: %d cells" % int((grid[clear] != 0).sum()))
        still_unknown = unknown & (dist_m > 0.3)
        self.assertTrue((grid[still_unknown] == -1).all())

    def test_3_local_costmap_follows_the_robot(self):
        """Each grid's window is centred on the robot of the update cycle that placed it: the
        footprint (centred on base_link) that cycle published just before the grid went out."""
        self.wait(NS + "local_costmap/costmap", numpy_msg(OccupancyGrid))
        start = rospy.get_time()
        deadline = time.monotonic() + WAIT_S
        while rospy.get_time() < start + 8.0:
            self.assertLess(time.monotonic(), deadline, "simulated time does not advance")
            time.sleep(0.1)
        with self.lock:
            # a subscriber that connects while the costmap is still being built gets its empty
            # 0 x 0 grid, as from costmap_2d (onNewSubscription before the first resize)
            # and only the grids of the 8 s watched here: the one sent when this node subscribed
            # can go out in the middle of one of the first cycles, which load the kernels and
            # may take a third of a second (one cycle's motion is then more than the bound below)
            grids = [g for g in self.local_grids
                     if (g.info.width or g.info.height) and g.header.stamp.to_sec() >= start]
            footprints = list(self.footprints["local_costmap"])
        self.assertGreater(len(grids), 5)
        stamps = [f.header.stamp for f in footprints]
        origins, offsets, robot = set(), [], []
        for msg in grids:
            self.assertEqual(msg.header.frame_id, "odom")
            self.assertEqual((msg.info.width, msg.info.height), (100, 100))
            ox, oy = msg.info.origin.position.x, msg.info.origin.position.y
            origins.add((round(ox, 3), round(oy, 3)))
            before = [i for i, t in enumerate(stamps) if t <= msg.header.stamp]
            if not before:
                continue
            points = footprints[before[-1]].polygon.points
            cx = sum(p.x for p in points) / len(points)
            cy = sum(p.y for p in points) / len(points)
            robot.append((cx, cy))
            offsets.append((ox + 2.5 - cx, oy + 2.5 - cy))
        self.assertGreater(len(origins), 3, "the window never moved")
        self.assertGreater(len(offsets), 3)
        travelled = math.hypot(robot[-1][0] - robot[0][0], robot[-1][1] - robot[0][1])
        self.assertGreater(travelled, 1.0)
        # the origin moves by whole cells (less than one cell behind the robot), plus at most one
        # cycle's motion when a grid went out in the middle of a cycle
        worst = max(max(abs(dx), abs(dy)) for dx, dy in offsets)
        self.assertLess(worst, 0.15, "window centre is %.3f m from the robot" % worst)

    def test_4_footprints_and_voxel_grid(self):
        for name in ("global_costmap", "local_costmap"):
            fp = self.wait(NS + name + "/footprint", PolygonStamped)
            self.assertEqual(len(fp.polygon.points), 4)
        vg = self.wait(NS + "local_costmap/voxel_layer/voxel_grid", voxel_grid_class())
        self.assertEqual((vg.size_x, vg.size_y, vg.size_z), (100, 100, 10))
        self.assertEqual(vg.header.frame_id, "odom")
        data = np.asarray(vg.data, dtype=np.uint32)
        self.assertEqual(data.shape, (10000,))
        marked = (data & np.uint32(0x3FF)) & (data >> np.uint32(16))
        self.assertGreater(int(np.count_nonzero(marked)), 0)


if __name__ == "__main__":
    rostest.rosrun(PKG, "demo_smoke", DemoSmoke)
