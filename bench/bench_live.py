#!/usr/bin/env python3
"""The live node on the wire: every shared conformance case played through `rosrun costmap_2d_py node`.

    /usr/bin/python3 bench/bench_live.py [--shared DIR] [--runs 2] [--only local_laser,...] [--cold] [--json OUT.json]

For each case folder in <shared>/conformance/cases (default shared: ../shared
from the repository root or from the main checkout of a git worktree, or
$COSTMAP_SHARED), the shared player
(<shared>/conformance/run_scenario.py, lockstep) plays the case into a
fresh node with a private roscore, --runs times, and writes timing.json:
the node process's schedstat CPU per update tick, its start-up CPU (node
start to ready, numba cache warm) and its peak RSS. Beside them the C++
costmap_2d_node's figures from <shared>/conformance/golden/<case>/timing.json,
and the ratio ours / C++. compare_outputs.py checks each run's grid and
published stream against the golden ones ("identical" column).

Rows: CPU per tick median (p95 beside it; the median over the runs of
each run's median, spread = the runs' medians), start-up CPU, peak RSS.
With --cold, one more run per case with NUMBA_CACHE_DIR pointed at a new,
empty folder (every kernel compiles, at start-up or when the first message
that needs it arrives): its node CPU from start to the end of playback,
which holds every compile (and the playback's own few tenths of a second),
against issue 10's 10 s.
A missing shared folder is said plainly and gives no rows (exit status 0:
the other suites still run). Runs go to build/bench/live/<case>/<k>/.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

NODE_CMD = "rosrun costmap_2d_py node"
TICK_BUDGET = ("ratio", 0.8)  # issue 10: <= 0.8x the C++ node's CPU per tick
RSS_BUDGET = ("max", 150.0)  # issue 10: peak RSS <= 150 MB on the small cases
COLD_BUDGET = ("max", 10.0)  # issue 10: cold start (empty numba cache) <= 10 s CPU


def _main_checkout():
    """The main checkout of this repository when REPO is a git worktree of it (else REPO)."""
    try:
        common_dir = subprocess.check_output(["git", "-C", common.REPO, "rev-parse", "--git-common-dir"],
                                             stderr=subprocess.DEVNULL, text=True).strip()
    except (OSError, subprocess.CalledProcessError):
        return common.REPO
    return os.path.dirname(os.path.abspath(os.path.join(common.REPO, common_dir)))


def shared_dir(option):
    """--shared, $COSTMAP_SHARED, ../shared from the repository root (or from
    the main checkout when this is a worktree), whichever holds conformance/."""
    for candidate in (option, os.environ.get("COSTMAP_SHARED"), os.path.join(common.REPO, "..", "shared"),
                      os.path.join(_main_checkout(), "..", "shared")):
        if candidate:
            path = os.path.abspath(candidate)
            if os.path.isfile(os.path.join(path, "conformance", "run_scenario.py")):
                return path
    return None


def run_case(shared, case, out_dir, setup, numba_cache_dir=None, extra_env=None):
    """Play `case` once into the live node (with numba's cache in
    `numba_cache_dir` when given, and the variables of `extra_env`, a dict,
    in its environment); (timing dict, identical bool or None, log path)."""
    conformance = os.path.join(shared, "conformance")
    log_path = out_dir + ".log"
    os.makedirs(os.path.dirname(out_dir), exist_ok=True)
    env = dict(os.environ)
    env.setdefault("ROS_HOSTNAME", "127.0.0.1")
    if numba_cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = numba_cache_dir
    env.update(extra_env or {})
    cmd = ["/usr/bin/python3", os.path.join(conformance, "run_scenario.py"), os.path.join(conformance, "cases", case),
           "--out", out_dir, "--node-cmd", NODE_CMD, "--setup", setup]
    with open(log_path, "w") as log:
        rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
    timing_path = os.path.join(out_dir, "timing.json")
    if rc != 0 or not os.path.isfile(timing_path):
        return None, None, log_path
    with open(timing_path) as handle:
        timing = json.load(handle)
    golden = os.path.join(conformance, "golden", case)
    identical = None
    if os.path.isdir(golden):
        with open(out_dir + ".compare", "w") as out:
            identical = subprocess.call(["/usr/bin/python3", os.path.join(conformance, "compare_outputs.py"), golden,
                                         out_dir], stdout=out, stderr=subprocess.STDOUT) == 0
    return timing, identical, log_path


def cold_row(shared, case, setup):
    """One run from a new, empty numba cache: the node's CPU to the end of playback."""
    cache_dir = tempfile.mkdtemp(prefix="bench_live_cold_")
    try:
        out_dir = os.path.join(common.REPO, "build", "bench", "live", case, "cold")
        timing, identical, log_path = run_case(shared, case, out_dir, setup, numba_cache_dir=cache_dir)
    finally:
        shutil.rmtree(cache_dir, ignore_errors=True)
    if timing is None:
        common.progress("%s cold run FAILED (see %s)" % (case, log_path))
        return common.row("live", "%s cold start: FAILED" % case, [])
    cpu = timing.get("node_cpu_s", {})
    common.progress("%s cold run: node CPU %.2f s (start-up %.2f s), peak RSS %.0f MB, %s"
                    % (case, cpu.get("total_at_end"), cpu.get("startup"), timing.get("node_peak_rss_mb"),
                       "identical" if identical else "DIFFERENT from golden"))
    return common.row("live", "%s cold start CPU (empty numba cache)" % case, [cpu.get("total_at_end")],
                      unit="s", metric="cpu", budget=COLD_BUDGET,
                      notes="node CPU from start to the end of playback, every compile in it; start-up %.2f s; "
                            "peak RSS %.0f MB; %s" % (cpu.get("startup"), timing.get("node_peak_rss_mb"),
                                                     "identical to golden" if identical else "DIFFERENT from golden"))


def golden_timing(shared, case):
    path = os.path.join(shared, "conformance", "golden", case, "timing.json")
    if not os.path.isfile(path):
        return None
    with open(path) as handle:
        return json.load(handle)


def tick_stats(timing):
    sched = (timing or {}).get("cpu_per_tick_ms", {}).get("schedstat", {})
    return sched.get("median"), sched.get("p95")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", default=None, help="the shared folder holding conformance/ (default ../shared)")
    parser.add_argument("--runs", type=int, default=2, help="runs per case (medians over them)")
    parser.add_argument("--only", default=None, help="comma-separated case names")
    parser.add_argument("--setup", default=os.path.join(common.REPO, "build", "ws", "devel", "setup.bash"))
    parser.add_argument("--cold", action="store_true",
                        help="one more run per case from an empty numba cache (cold start CPU)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)

    shared = shared_dir(args.shared)
    if shared is None:
        print("bench_live: no shared conformance folder (looked for --shared, $COSTMAP_SHARED and %s): "
              "no live rows" % os.path.abspath(os.path.join(common.REPO, "..", "shared")))
        common.emit([], ["--json", args.json] if args.json else [], "live node (no shared folder)")
        return 0
    cases_dir = os.path.join(shared, "conformance", "cases")
    cases = sorted(d for d in os.listdir(cases_dir) if os.path.isfile(os.path.join(cases_dir, d, "params.yaml")))
    if args.only:
        wanted = args.only.split(",")
        cases = [c for c in cases if c in wanted]
    common.progress("live cases from %s: %s (load average %.2f)" % (cases_dir, ", ".join(cases), os.getloadavg()[0]))

    rows = []
    for case in cases:
        medians, p95s, startups, rss, verdicts = [], [], [], [], []
        for k in range(args.runs):
            out_dir = os.path.join(common.REPO, "build", "bench", "live", case, str(k))
            timing, identical, log_path = run_case(shared, case, out_dir, args.setup)
            if timing is None:
                common.progress("%s run %d FAILED (see %s)" % (case, k, log_path))
                verdicts.append(False)
                continue
            med, p95 = tick_stats(timing)
            medians.append(med)
            p95s.append(p95)
            startups.append(timing.get("node_cpu_s", {}).get("startup"))
            rss.append(timing.get("node_peak_rss_mb"))
            verdicts.append(identical)
            common.progress("%s run %d: CPU per tick median %.3f ms, p95 %.3f ms, start-up %.2f s, peak RSS %.0f MB, %s"
                            % (case, k, med, p95, startups[-1], rss[-1],
                               "identical" if identical else "DIFFERENT from golden"))
        golden = golden_timing(shared, case)
        cpp_med, cpp_p95 = tick_stats(golden)
        same = "identical to golden in %d of %d runs" % (sum(1 for v in verdicts if v), len(verdicts))
        if not medians:
            rows.append(common.row("live", "%s: FAILED" % case, [], notes=same))
            continue
        tick = common.row("live", "%s CPU per tick" % case, medians, unit="ms", metric="cpu",
                          cpp=cpp_med, budget=TICK_BUDGET, p95=common.median(p95s),
                          notes="schedstat of the node process per update tick, median of %d runs' medians; %s"
                                % (len(medians), same))
        tick["cpp_p95"] = cpp_p95
        rows.append(tick)
        rows.append(common.row("live", "%s start-up CPU" % case, startups, unit="s", metric="cpu",
                               cpp=(golden or {}).get("node_cpu_s", {}).get("startup")))
        rows.append(common.row("live", "%s peak RSS" % case, rss, unit="MB", metric="rss", budget=RSS_BUDGET,
                               cpp=(golden or {}).get("node_peak_rss_mb")))
        if args.cold:
            rows.append(cold_row(shared, case, args.setup))
    common.emit(rows, ["--json", args.json] if args.json else [], "live node, shared conformance cases")
    return 0


if __name__ == "__main__":
    sys.exit(main())
