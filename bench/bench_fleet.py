#!/usr/bin/env python3
"""Fleet replay throughput: bags per minute and cycles per second on a local Dask cluster of 1 and 2 workers, and one replay against its bag's own duration.

    /usr/bin/python3 bench/bench_fleet.py [--bags 8] [--duration 10] [--repeats 2] [--json OUT.json]

The bags are sim/fleet_bags.py's drives (a 160 x 160 global costmap:
static + laser obstacle layer + inflation, test/data/fleet/params_a.yaml),
written once to build/bench/fleet_bags/. For each worker count a
LocalCluster is started (not timed), every worker replays one bag untimed
(it loads the kernels from numba's cache), then the whole set is replayed
`repeats` times through tools/fleet.py's run_tasks, timed on the wall
clock from the first submission to the last result.

Real time: BagReplay in this process over one fleet bag and over the
local_laser conformance case (after a warm-up replay), wall time against
the bag's duration (last message minus first).
"""

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (sets sys.path and NUMBA_CACHE_DIR)

PARAMS = os.path.join(common.REPO, "test", "data", "fleet", "params_a.yaml")


def make_bags(count, duration_s):
    from costmap_2d_py.sim import fleet_bags

    folder = os.path.join(common.REPO, "build", "bench", "fleet_bags", "%gs" % duration_s)
    wanted = [os.path.join(folder, "drive_%d.bag" % seed) for seed in range(count)]
    if not all(os.path.exists(p) for p in wanted):
        common.progress("writing %d bags of %g s in %s" % (count, duration_s, os.path.relpath(folder, common.REPO)))
        fleet_bags.write_fleet_bags(folder, count, duration_s)
    return wanted


def fleet_runs(bags, workers, repeats):
    """[(wall_s, cycles)] of `repeats` runs of all bags on `workers` workers."""
    from costmap_2d_py.tools import fleet, replay

    params = replay.load_params_yaml(PARAMS)
    jobs = [(bag, params, "costmap_node", "costmap") for bag in bags]
    runs = []
    with fleet.Cluster(workers=workers) as cluster:
        cluster.client.wait_for_workers(workers)
        fleet.run_tasks(cluster.client, jobs[:workers], progress=False)  # warm-up: each worker loads the kernels
        for k in range(repeats):
            started = time.perf_counter()
            results = fleet.run_tasks(cluster.client, jobs, progress=False)
            wall = time.perf_counter() - started
            bad = [r["bag"] for r in results if not r["ok"]]
            if bad:
                raise RuntimeError("bags failed: %s" % bad)
            runs.append((wall, sum(r["cycles"] for r in results)))
            common.progress("%d worker(s), run %d/%d: %.1f s" % (workers, k + 1, repeats, wall))
    return runs


def realtime_runs(bag, repeats):
    """[(wall_s, duration_s, ticks)] of in-process replays of `bag` (after one warm-up)."""
    from costmap_2d_py.tools import replay

    params_path = PARAMS if "fleet_bags" in bag else os.path.join(os.path.dirname(bag), "params.yaml")
    params = replay.load_params_yaml(params_path)
    runs = []
    for k in range(repeats + 1):
        started = time.perf_counter()
        events = replay.read_bag_events(bag)
        run = replay.BagReplay(params, events)
        run.run()
        wall = time.perf_counter() - started
        stamps = [e[0] for e in events]
        if k:
            runs.append((wall, (max(stamps) - min(stamps)) / 1e9, run.ticks_done))
    return runs


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bags", type=int, default=8)
    parser.add_argument("--duration", type=float, default=10.0, help="seconds of driving per bag")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    bags = make_bags(args.bags, args.duration)
    load = "%.2f" % os.getloadavg()[0]
    rows = []
    for workers in [int(w) for w in args.workers.split(",")]:
        runs = fleet_runs(bags, workers, args.repeats)
        cycles = runs[0][1]
        section = "fleet %d x %g s bags" % (len(bags), args.duration)
        rows.append(common.row(section, "%d worker%s: the whole set" % (workers, "s" if workers > 1 else ""),
                               [w for w, _ in runs], work=cycles, work_unit=" cycles",
                               notes="%d cycles per run; load average %s at the start" % (cycles, load)))
        rows.append(common.row(section, "%d worker%s: bags per minute" % (workers, "s" if workers > 1 else ""),
                               [60.0 * len(bags) / w for w, _ in runs], unit="bags/min", metric="rate"))
    for label, bag in (("fleet bag drive_0", bags[0]),
                       ("case local_laser", os.path.join(common.CONFORMANCE_DATA, "local_laser", "input.bag"))):
        runs = realtime_runs(bag, args.repeats)
        duration = runs[0][1]
        rows.append(common.row("replay vs real time", "%s (%.1f s, %d ticks)" % (label, duration, runs[0][2]),
                               [d / w for w, d, _ in runs], unit="x real time", metric="rate",
                               notes="one BagReplay in-process, bag read included: %.2f s wall for %.1f s of bag"
                                     % (common.median([w for w, _, _ in runs]), duration)))
    common.emit(rows, ["--json", args.json] if args.json else [], title="fleet replay")
    return 0


if __name__ == "__main__":
    sys.exit(main())
