#!/usr/bin/env python3
"""Benchmark: one full inflation of a large grid, both inflation modes (prints, asserts nothing).

Default: 4000 x 4000 cells at 0.05 m, ~3 % lethal cells at random,
inflation_radius 0.55 m, cost_scaling_factor 10, a square footprint with an
inscribed radius of 0.3 m. Each mode is run once to compile (or load the
numba cache), then timed warm over --repeat runs of InflationLayer.update_costs
on the whole grid (the master grid is restored before each run).

    /usr/bin/python3 bench/bench_inflation.py [--size 4000] [--density 0.03] [--repeat 3]
"""

import argparse
import os
import sys
import time

_REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(_REPO, "src"))
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(_REPO, "build", "numba_cache"))

import numpy as np  # noqa: E402

from costmap_2d_py.host import InMemoryHost  # noqa: E402
from costmap_2d_py.layered_costmap import LayeredCostmap  # noqa: E402
from costmap_2d_py.layers.inflation_layer import InflationLayer  # noqa: E402


def make_layer(size, resolution, mode):
    root = InMemoryHost("/")
    root.set_param("/bench/costmap/inflation/inflation_mode", mode)
    layers = LayeredCostmap("map", False, False)
    layers.resize_map(size, size, resolution, 0.0, 0.0)
    layer = InflationLayer()
    layer.initialize(layers, "costmap/inflation", root.child("/bench/costmap/inflation"), root)
    layers.add_plugin(layer)
    half = 0.3
    layers.set_footprint(np.array([[half, half], [half, -half], [-half, -half], [-half, half]]))
    return layers, layer


def run(size, density, repeat, resolution=0.05):
    rng = np.random.default_rng(1)
    grid = np.where(rng.random((size, size)) < density, 254, 0).astype(np.uint8)
    results = {}
    for mode in ("reference", "distance_transform"):
        layers, layer = make_layer(size, resolution, mode)
        master = layers.get_costmap()
        t0 = time.perf_counter()
        master.costmap[:, :] = grid
        layer.update_costs(master, 0, 0, size, size)
        first = time.perf_counter() - t0
        times = []
        for _ in range(repeat):
            master.costmap[:, :] = grid
            t0 = time.perf_counter()
            layer.update_costs(master, 0, 0, size, size)
            times.append(time.perf_counter() - t0)
        results[mode] = master.costmap.copy()
        print(
            "%-18s %dx%d @%.2f m, %.1f%% lethal, r=%d cells: first call %.3f s, warm best %.3f s, mean %.3f s"
            % (mode, size, size, resolution, 100.0 * density, layer.cell_inflation_radius,
               first, min(times), sum(times) / len(times))
        )
    differ = np.count_nonzero(results["reference"] != results["distance_transform"])
    print("cells where the modes differ: %d of %d (%.4f%%)" % (differ, size * size, 100.0 * differ / (size * size)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=4000)
    parser.add_argument("--density", type=float, default=0.03)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    run(args.size, args.density, args.repeat)


if __name__ == "__main__":
    main()
