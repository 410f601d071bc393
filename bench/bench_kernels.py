#!/usr/bin/env python3
"""Kernel benchmarks: inflation, raytracing, sensor ingestion and the OccupancyGrid path, each through its layer API.

    /usr/bin/python3 bench/bench_kernels.py [--repeats 9] [--size 4000] [--only inflation,raytrace,ingest,grid]
                                            [--json OUT.json]

Rows (median of interleaved repetitions after one untimed warm-up):
- inflation of the 4000 x 4000 floor plan (common.floor_plan, 0.05 m,
  inflation_radius 0.55, cost_scaling_factor 10, robot_radius 0.3): a full
  re-inflation (InflationLayer.update_costs over the whole grid, the master
  restored untimed before each run), "reference" and "distance_transform"
  modes; and of a 200 x 200 window of the same plan (a rolling local
  costmap), where one sample is the mean of 20 calls (each restoring the
  40 000-cell window first, included);
- raytracing: 720 beams of 3 m from the centre of a grid, through
  ObstacleLayer.raytrace_freespace (2D, 0.05 m: 60 cells a ray) and
  VoxelLayer.raytrace_freespace (3D, 0.05 m x 0.2 m, 10 voxels high);
- ingestion: a 50 000-point PointCloud2 (bytes, point_step 16, 5 % NaN)
  and a 720-beam LaserScan through the obstacle layer's callbacks into an
  ObservationBuffer (decode, transform to the global frame, height filter);
- the 4000 x 4000 OccupancyGrid: cost translation + message + serialization,
  rospy.numpy_msg (the node's path) and plain genpy (data as a list).
"""

import argparse
import io
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (sets sys.path and NUMBA_CACHE_DIR)

import numpy as np  # noqa: E402

from costmap_2d_py.footprint import make_footprint_from_radius  # noqa: E402
from costmap_2d_py.host import InMemoryHost  # noqa: E402
from costmap_2d_py.layered_costmap import LayeredCostmap  # noqa: E402
from costmap_2d_py.layers.inflation_layer import InflationLayer  # noqa: E402
from costmap_2d_py.layers.obstacle_layer import ObstacleLayer  # noqa: E402
from costmap_2d_py.layers.voxel_layer import VoxelLayer  # noqa: E402
from costmap_2d_py.observation import Observation, ObservationBuffer  # noqa: E402

RESOLUTION = 0.05
INFLATION_RADIUS = 0.55
COST_SCALING_FACTOR = 10.0
ROBOT_RADIUS = 0.3
SMALL_WINDOW = 200
SMALL_INNER = 20


# --------------------------------------------------------------------------
# Inflation


def inflation_layer(size, mode, resolution=RESOLUTION):
    """A LayeredCostmap size x size (track_unknown) with one InflationLayer in `mode`."""
    root = InMemoryHost("/")
    ns = "/bench/costmap/inflation"
    root.set_param(ns + "/inflation_mode", mode)
    root.set_param(ns + "/inflation_radius", INFLATION_RADIUS)
    root.set_param(ns + "/cost_scaling_factor", COST_SCALING_FACTOR)
    layers = LayeredCostmap("map", False, True)
    layers.resize_map(size, size, resolution, 0.0, 0.0)
    layer = InflationLayer()
    layer.initialize(layers, "costmap/inflation", root.child(ns), root)
    layers.add_plugin(layer)
    layers.set_footprint(make_footprint_from_radius(ROBOT_RADIUS))
    return layers, layer


def inflation_items(size, costs, small_costs):
    items = []
    results = {}
    for mode in ("reference", "distance_transform"):
        layers, layer = inflation_layer(size, mode)
        master = layers.get_costmap()

        def prepare(master=master, costs=costs):
            master.costmap[:, :] = costs

        def run(_, layer=layer, master=master, mode=mode):
            layer.update_costs(master, 0, 0, size, size)
            results[mode] = master.costmap

        items.append(common.Item("inflate %d %s" % (size, mode), run, prepare))

        small_layers, small_layer = inflation_layer(SMALL_WINDOW, mode)
        small_master = small_layers.get_costmap()

        def run_small(_, layer=small_layer, master=small_master):
            master.costmap[:, :] = small_costs
            layer.update_costs(master, 0, 0, SMALL_WINDOW, SMALL_WINDOW)

        items.append(common.Item("inflate %d %s" % (SMALL_WINDOW, mode), run_small, inner=SMALL_INNER))
    return items, results


# --------------------------------------------------------------------------
# Raytracing


def _obstacle_like_layer(cls, size, resolution, extra_params=None):
    root = InMemoryHost("/")
    ns = "/bench/costmap/obstacles"
    for key, value in (extra_params or {}).items():
        root.set_param(ns + "/" + key, value)
    layers = LayeredCostmap("map", False, False)
    layers.resize_map(size, size, resolution, 0.0, 0.0)
    layer = cls()
    layer.initialize(layers, "costmap/obstacles", root.child(ns), root)
    layers.add_plugin(layer)
    layers.set_footprint(make_footprint_from_radius(ROBOT_RADIUS))
    return layers, layer


def beam_endpoints(n_beams, length, cx, cy, z=0.3):
    angles = np.linspace(-math.pi, math.pi, n_beams, endpoint=False)
    return np.stack([cx + length * np.cos(angles), cy + length * np.sin(angles),
                     np.full(n_beams, z)], axis=1).astype(np.float32)


def raytrace_items():
    n_beams, length = 720, 3.0
    size = 200  # 10 m at 0.05 m
    centre = size * RESOLUTION / 2
    items = []
    _, layer2d = _obstacle_like_layer(ObstacleLayer, size, RESOLUTION)
    obs2d = Observation((centre, centre, 0.3), beam_endpoints(n_beams, length, centre, centre), 2.5, length)

    def run2d(_):
        layer2d.raytrace_freespace(obs2d, 1e30, 1e30, -1e30, -1e30)

    items.append(common.Item("raytrace 2d", run2d, inner=10))

    _, layer3d = _obstacle_like_layer(VoxelLayer, size, RESOLUTION)
    obs3d = Observation((centre, centre, 0.3), beam_endpoints(n_beams, length, centre, centre, z=0.3), 2.5, length)

    def run3d(_):
        layer3d.raytrace_freespace(obs3d, 1e30, 1e30, -1e30, -1e30)

    items.append(common.Item("raytrace 3d", run3d, inner=10))
    cells_2d = n_beams * int(math.ceil(length / RESOLUTION))
    return items, n_beams, cells_2d


# --------------------------------------------------------------------------
# Ingestion


CLOUD_W, CLOUD_H = 250, 200  # 50 000 points


def camera_cloud(rng, width=CLOUD_W, height=CLOUD_H, nan_fraction=0.05):
    """An organised depth cloud in an optical frame (z forward, x right, y down):
    depths 0.4-4 m over a 60 x 45 degree field, some NaN. float32 (N, 3)."""
    u = np.linspace(-0.5, 0.5, width, dtype=np.float32) * np.float32(math.tan(math.radians(30)) * 2)
    v = np.linspace(-0.5, 0.5, height, dtype=np.float32) * np.float32(math.tan(math.radians(22.5)) * 2)
    uu, vv = np.meshgrid(u, v)
    depth = rng.uniform(0.4, 4.0, size=uu.shape).astype(np.float32)
    pts = np.stack([uu * depth, vv * depth, depth], axis=-1).reshape(-1, 3)
    pts[rng.random(pts.shape[0]) < nan_fraction] = np.nan
    return pts


def laser_ranges(rng, n=720):
    ranges = rng.uniform(0.3, 5.0, size=n).astype(np.float32)
    ranges[rng.random(n) < 0.05] = np.inf
    return ranges


def ingest_items(rng):
    host = InMemoryHost("/")
    # odom <- base_link <- camera (optical: z forward) and laser
    host.transforms.set("odom", "base_link", (1.0, 2.0, 0.0), yaw=0.3)
    host.transforms.set("base_link", "camera", (0.1, 0.0, 0.9),
                        quaternion=(-0.5, 0.5, -0.5, 0.5))
    host.transforms.set("base_link", "laser", (0.2, 0.0, 0.15))
    layers = LayeredCostmap("odom", True, False)
    layers.resize_map(120, 120, RESOLUTION, 0.0, 0.0)
    layer = ObstacleLayer()
    layer.initialize(layers, "costmap/obstacles", host.child("/bench/costmap/obstacles"), host)
    cloud_buffer = ObservationBuffer("cloud", 0.0, 0.0, 0.05, 1.2, 3.0, 3.5, host, "odom", "", 0.2)
    laser_buffer = ObservationBuffer("scan", 0.0, 0.0, -1.0, 2.0, 2.5, 3.0, host, "odom", "", 0.2)
    cloud = common.light_point_cloud2(camera_cloud(rng), "camera", 10.0, width=CLOUD_W)
    scan = common.light_laser_scan(laser_ranges(rng), "laser", 10.0, -math.pi, 2 * math.pi / 720)

    def run_cloud(_):
        layer.point_cloud2_callback(cloud, cloud_buffer)

    def run_scan(_):
        layer.laser_scan_callback(scan, laser_buffer)

    run_cloud(None)
    kept = cloud_buffer.observation_list[0].cloud.shape[0]
    return ([common.Item("ingest cloud", run_cloud, inner=5), common.Item("ingest scan", run_scan, inner=20)],
            CLOUD_W * CLOUD_H, kept)


# --------------------------------------------------------------------------
# OccupancyGrid


def grid_items(costs):
    from nav_msgs.msg import OccupancyGrid

    from costmap_2d_py.costmap_2d import Costmap2D
    from costmap_2d_py.ros import conversions
    from costmap_2d_py.ros.publisher import Costmap2DPublisher

    size_y, size_x = costs.shape
    costmap = Costmap2D(size_x, size_y, RESOLUTION, 0.0, 0.0)
    costmap.costmap[:, :] = costs
    publisher = Costmap2DPublisher(InMemoryHost("/bench"), costmap, "map")
    sizes = {}

    def run_numpy(_):
        grid = publisher.prepare_grid()
        msg = conversions.grid_to_message(grid)
        buff = io.BytesIO()
        msg.serialize(buff)  # numpy_msg: serialize_numpy underneath
        sizes["numpy"] = buff.tell()

    def run_genpy(_):
        grid = publisher.prepare_grid()
        msg = OccupancyGrid()
        msg.header = conversions.make_header("map", grid.header.stamp)
        msg.info.resolution = grid.info.resolution
        msg.info.width, msg.info.height = grid.info.width, grid.info.height
        msg.info.origin.orientation.w = 1.0
        msg.data = grid.data.tolist()
        buff = io.BytesIO()
        msg.serialize(buff)
        sizes["genpy"] = buff.tell()

    return [common.Item("grid numpy_msg", run_numpy), common.Item("grid genpy", run_genpy, repeats=3)], sizes


# --------------------------------------------------------------------------


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--size", type=int, default=4000)
    parser.add_argument("--only", default="inflation,raytrace,ingest,grid")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    only = set(args.only.split(","))
    cpp = common.load_cpp_reference()["big_map"]
    rng = np.random.default_rng(3)

    occupancy = common.floor_plan(args.size, RESOLUTION)
    costs = common.occupancy_to_costs(occupancy)
    lethal_pct = 100.0 * np.count_nonzero(costs == 254) / costs.size
    # the rolling window: a 10 x 10 m piece of the plan around a corridor crossing
    y0 = x0 = args.size // 3
    small_costs = np.ascontiguousarray(costs[y0:y0 + SMALL_WINDOW, x0:x0 + SMALL_WINDOW])

    items = []
    if "inflation" in only:
        inflation, inflated = inflation_items(args.size, costs, small_costs)
        items += inflation
    if "raytrace" in only:
        ray_items, n_beams, cells_2d = raytrace_items()
        items += ray_items
    if "ingest" in only:
        ingest, cloud_points, kept_points = ingest_items(rng)
        items += ingest
    if "grid" in only:
        grid, grid_sizes = grid_items(costs)
        items += grid
    samples = common.run_interleaved(items, args.repeats, warmup=1, label="kernels")
    walls = {name: [s.wall for s in values] for name, values in samples.items()}
    cpus = {name: [s.cpu for s in values] for name, values in samples.items()}

    rows = []
    n_cells = args.size * args.size
    big = "%d x %d" % (args.size, args.size)
    if "inflation" in only:
        differ = int(np.count_nonzero(inflated["reference"] != inflated["distance_transform"]))
        plan = "floor plan %s @ %.2f m, %.1f %% lethal, r = 11 cells" % (big, RESOLUTION, lethal_pct)
        for mode, limit in (("reference", 0.5), ("distance_transform", 0.1)):
            rows.append(common.row(
                "inflation", "%s full, %s mode" % (big, mode), walls["inflate %d %s" % (args.size, mode)],
                work=n_cells, work_unit="cells", cpp=cpp["full_inflation_s"], budget=("ratio", limit),
                notes=plan + "; CPU %.3f s" % common.median(cpus["inflate %d %s" % (args.size, mode)])
                + ("; the modes differ in %d cells (%.4f %%)" % (differ, 100.0 * differ / n_cells)
                   if mode == "distance_transform" else ""),
                cpp_note="one full inflation pass of its own 4000 x 4000 map (issue 6)"
                if mode == "reference" else ""))
        for mode in ("reference", "distance_transform"):
            rows.append(common.row(
                "inflation", "%d x %d window, %s mode" % (SMALL_WINDOW, SMALL_WINDOW, mode),
                [1e3 * v for v in walls["inflate %d %s" % (SMALL_WINDOW, mode)]], unit="ms",
                work=SMALL_WINDOW ** 2, work_unit="cells",
                notes="mean of %d calls a sample, each restoring the window first" % SMALL_INNER
                if mode == "reference" else ""))
    if "raytrace" in only:
        for name, label in (("raytrace 2d", "2D obstacle layer"), ("raytrace 3d", "3D voxel layer")):
            rows.append(common.row(
                "raytrace", "720 beams x 3 m, %s" % label, [1e3 * v for v in walls[name]], unit="ms",
                work=n_beams, work_unit="rays",
                notes=("0.05 m cells: %d cells a scan (%.0f M cells/s)"
                       % (cells_2d, cells_2d / common.median(walls[name]) / 1e6))
                + ("; z 0.2 m x 10 voxels" if "3d" in name else "")))
    if "ingest" in only:
        rows.append(common.row(
            "ingest", "PointCloud2 50 000 pts -> global-frame points", [1e3 * v for v in walls["ingest cloud"]],
            unit="ms", work=cloud_points, work_unit="points",
            notes="ObstacleLayer.point_cloud2_callback: decode, transform, height filter (%d points kept)"
            % kept_points))
        rows.append(common.row(
            "ingest", "LaserScan 720 beams -> global-frame points", [1e3 * v for v in walls["ingest scan"]],
            unit="ms", work=720, work_unit="points", notes="ObstacleLayer.laser_scan_callback"))
    if "grid" in only:
        rows.append(common.row(
            "publish", "OccupancyGrid %s: translate + message + serialize, numpy_msg" % big,
            [1e3 * v for v in walls["grid numpy_msg"]], unit="ms", work=n_cells, work_unit="cells",
            notes="%d bytes serialized" % grid_sizes.get("numpy", 0)))
        rows.append(common.row(
            "publish", "OccupancyGrid %s: same, plain genpy (data as a list)" % big,
            [1e3 * v for v in walls["grid genpy"]], unit="ms", work=n_cells, work_unit="cells"))
    common.emit(rows, ["--json", args.json] if args.json else [], title="kernels")
    return 0


if __name__ == "__main__":
    sys.exit(main())
