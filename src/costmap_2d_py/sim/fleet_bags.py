"""Short bags of a simulated robot for the fleet replay: a small map, a drive, a laser ray-cast on the map and its extra obstacles.

    rosrun costmap_2d_py fleet_bags --out DIR [--count 3] [--duration 4]

Each bag is laid out like the conformance cases (test/data/conformance): it
starts at T0 = 1000 s; `/map` (a 8 x 8 m room at 0.05 m with a dividing
wall and a doorway) and `/tf_static` (map -> odom, base_link -> laser) are
latched at T0; odom -> base_link on `/tf` at 20 Hz; `/scan` (360 beams over
270 deg, range_max 4 m) at 10 Hz. Bag k differs from bag j in the doorway's
place, in the boxes and pillars that stand near the robot's loop (the
laser sees them, the map does not) and in the laser's noise; the same
(seed, duration) always gives the same messages.

The world and the robot are sim/world.py's and sim/robot.py's SimRobot; the
messages and the bag file are written by ros/bag_io.py.
"""

import argparse
import math
import os
import sys

import numpy as np

from ..map_io import MapGrid
from .robot import SimRobot, static_transforms

NS_PER_S = 10 ** 9
T0_NS = 1000 * NS_PER_S
RESOLUTION = 0.05
ROOM_M = 8.0
TF_RATE = 20.0
SCAN_RATE = 10.0
LOOP = [[-2.5, -2.5], [2.5, -2.5], [2.5, 2.5], [-2.5, 2.5]]
LASER = {"beams": 360, "fov_deg": 270.0, "range_min": 0.05, "range_max": 4.0, "noise_std": 0.005,
         "dropout_rate": 0.0}


class DriveRecording:
    """What one simulated drive produced, as plain arrays (no ROS types).

    grid: the map (map_io.MapGrid); static: [(parent, child, (x, y, z),
    (qx, qy, qz, qw))]; odom: (N, 4) float64 rows (t_ns, x, y, yaw) of
    base_link in odom; scans: [(t_ns, ranges float32)]; laser: the
    sim.world.LaserModel; frames: the robot's frame names."""

    def __init__(self, grid, static, odom, scans, laser, frames):
        self.grid = grid
        self.static = static
        self.odom = odom
        self.scans = scans
        self.laser = laser
        self.frames = frames


def room_grid(seed):
    """The room: walls around it and across it at y = 0, with a 1.2 m doorway
    whose centre depends on the seed; int8 0 / 100, origin (-4, -4)."""
    cells = int(round(ROOM_M / RESOLUTION))
    data = np.zeros((cells, cells), dtype=np.int8)
    data[:3, :] = data[-3:, :] = 100
    data[:, :3] = data[:, -3:] = 100
    centres = -ROOM_M / 2 + (np.arange(cells) + 0.5) * RESOLUTION
    door_x = (-1.0, 0.0, 1.0)[seed % 3]
    wall_rows = np.abs(centres) < 0.1
    wall_cols = (np.abs(centres) < 1.8) & (np.abs(centres - door_x) > 0.6)
    data[np.ix_(wall_rows, wall_cols)] = 100
    return MapGrid(data, RESOLUTION, -ROOM_M / 2, -ROOM_M / 2, 0.0, "map")


def near_path_obstacles(seed):
    """Boxes and pillars beside the first legs of the loop, 0.35 .. 0.7 m
    from its centre line (so a wider footprint meets them and a narrow one
    does not)."""
    rng = np.random.default_rng(1000 + seed)
    obstacles = []
    for along in (-1.6, -0.6, 0.6, 1.6):
        side = rng.choice((-1.0, 1.0))
        offset = side * rng.uniform(0.35, 0.7)
        if rng.random() < 0.5:
            obstacles.append({"type": "cylinder", "x": along, "y": -2.5 + offset, "radius": 0.1, "height": 1.0})
        else:
            obstacles.append({"type": "box", "x": along, "y": -2.5 + offset, "size_x": 0.3, "size_y": 0.2,
                              "height": 1.0, "yaw": float(rng.uniform(-0.5, 0.5))})
    return obstacles


def simulate_drive(seed=0, duration_s=4.0):
    """One drive along LOOP from its first corner: a DriveRecording."""
    if not duration_s > 0:
        raise ValueError("duration_s must be > 0, got %r" % duration_s)
    grid = room_grid(seed)
    robot = SimRobot({"waypoints": LOOP, "obstacles": near_path_obstacles(seed), "laser": LASER, "seed": seed,
                      "odom_offset": [0.2, -0.1, 0.02], "laser_pose": [0.15, 0.0, 0.2, 0.0]}, grid)
    tf_ns = int(round(NS_PER_S / TF_RATE))
    scan_every = int(round(TF_RATE / SCAN_RATE))
    steps = int(math.floor(duration_s * TF_RATE + 1e-9))
    odom, scans = [], []
    for k in range(steps + 1):
        t_ns = T0_NS + k * tf_ns
        if k:
            robot.drive(tf_ns / NS_PER_S)
        x, y, yaw = robot.odom_pose()
        odom.append((t_ns, x, y, yaw))
        if k % scan_every == 0:
            scans.append((t_ns, robot.scan()))
    frames = {name: robot.p[name] for name in ("map_frame", "odom_frame", "base_frame", "laser_frame")}
    # the camera is not recorded: only map -> odom and base -> laser are static here
    static = [t for t in static_transforms(robot) if t[1] in (frames["odom_frame"], frames["laser_frame"])]
    return DriveRecording(grid, static, np.array(odom, dtype=np.float64), scans, robot.laser, frames)


def write_fleet_bags(out_dir, count=3, duration_s=4.0, first_seed=0):
    """Write out_dir/drive_<seed>.bag for `count` seeds; returns the paths."""
    from ..ros.bag_io import write_drive_bag

    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for seed in range(first_seed, first_seed + count):
        path = os.path.join(out_dir, "drive_%d.bag" % seed)
        write_drive_bag(path, simulate_drive(seed, duration_s), T0_NS, SCAN_RATE)
        paths.append(path)
    return paths


def main(argv=None):
    parser = argparse.ArgumentParser(prog="fleet_bags", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="folder for drive_<seed>.bag")
    parser.add_argument("--count", type=int, default=3)
    parser.add_argument("--duration", type=float, default=4.0, help="seconds of driving per bag")
    parser.add_argument("--first-seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.count < 1:
        parser.error("--count must be >= 1")
    paths = write_fleet_bags(args.out, args.count, args.duration, args.first_seed)
    print("wrote %d bags of %g s in %s" % (len(paths), args.duration, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
