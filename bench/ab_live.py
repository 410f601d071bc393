#!/usr/bin/env python3
"""Interleaved A/B of the live node: two trees, or one tree under two environments.

    /usr/bin/python3 bench/ab_live.py --a TREE [--a-env NAME=VALUE ...] --b TREE [--b-env NAME=VALUE ...]
        [--only static_only,local_laser] [--pairs 4] [--shared DIR] [--json OUT.json]

TREE is a checkout whose `make build` has run (its build/ws/devel/setup.bash
is sourced for the node), or a setup.bash itself; --a and --b may name the
same tree, with different --a-env / --b-env (e.g. NUMBA_OPT=1). For each
shared conformance case, one untimed run of each side first (numba's
cache filled, the files read), then --pairs pairs, A before B in each:
the machine's slow and fast stretches fall on both sides alike, which
runs of one side and then the other cannot promise. Each run is the
shared player's lockstep playback (bench_live.run_case), compared with the
golden grid and stream.

Per case it prints every run's CPU per tick median (schedstat of the node
process, the player's timing.json) and start-up CPU, then each side's
median over its runs, the change from A to B, and in how many pairs B
cost less than A. This is how bench/README's rounds measured a change:
a single run's median moves by 10-20 % on this machine from one minute
to the next, so one pair proves nothing and a change smaller than the
spread of the runs needs more pairs (or is none).
Runs go to build/bench/ab/<case>/<a|b><k>/.
"""

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_live  # noqa: E402
import common  # noqa: E402


def setup_file(tree):
    """The setup.bash that runs `tree`'s node: TREE/build/ws/devel/setup.bash
    for a checkout, or the file itself. ValueError when neither exists."""
    path = os.path.abspath(tree)
    if os.path.isfile(path):
        return path
    built = os.path.join(path, "build", "ws", "devel", "setup.bash")
    if os.path.isfile(built):
        return built
    raise ValueError("%s is neither a setup.bash nor a tree built with `make build` (no %s)" % (tree, built))


def parse_env(assignments):
    """["NAME=VALUE", ...] -> {NAME: VALUE}; ValueError for one without a name."""
    env = {}
    for item in assignments or ():
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ValueError("an environment setting is NAME=VALUE, got %r" % item)
        env[name] = value
    return env


def summarize(a_ticks, b_ticks):
    """The comparison of two sides' per-run figures, runs paired in order
    (a_ticks[k] and b_ticks[k] were run one after the other; None for a
    failed run, which drops its pair). Returns a dict: a and b (medians
    over each side's runs), a_range and b_range ((lowest, highest) of each
    side: the noise to read the change against), change (b / a - 1),
    pairs, b_better (pairs in which B cost less)."""
    pairs = [(a, b) for a, b in zip(a_ticks, b_ticks) if a is not None and b is not None]
    if not pairs:
        return {"a": None, "b": None, "a_range": None, "b_range": None, "change": None, "pairs": 0, "b_better": 0}
    a_values = [a for a, _ in pairs]
    b_values = [b for _, b in pairs]
    a_median = common.median(a_values)
    b_median = common.median(b_values)
    return {"a": a_median, "b": b_median, "a_range": (min(a_values), max(a_values)),
            "b_range": (min(b_values), max(b_values)),
            "change": b_median / a_median - 1.0 if a_median else None,
            "pairs": len(pairs), "b_better": sum(1 for a, b in pairs if b < a)}


def _one_run(shared, case, out_dir, setup, env):
    timing, identical, log_path = bench_live.run_case(shared, case, out_dir, setup, extra_env=env)
    if timing is None:
        return {"tick_ms": None, "startup_s": None, "identical": False, "log": log_path}
    median, _ = bench_live.tick_stats(timing)
    return {"tick_ms": median, "startup_s": timing.get("node_cpu_s", {}).get("startup"), "identical": identical,
            "log": log_path}


def _describe(run):
    if run["tick_ms"] is None:
        return "FAILED (see %s)" % run["log"]
    return "%.3f ms, start-up %.2f s, %s" % (run["tick_ms"], run["startup_s"],
                                             "identical" if run["identical"] else "DIFFERENT from golden")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--a", required=True, help="tree (or setup.bash) of side A")
    parser.add_argument("--b", required=True, help="tree (or setup.bash) of side B")
    parser.add_argument("--a-env", action="append", default=[], metavar="NAME=VALUE",
                        help="a variable for side A's node (repeatable)")
    parser.add_argument("--b-env", action="append", default=[], metavar="NAME=VALUE",
                        help="a variable for side B's node (repeatable)")
    parser.add_argument("--pairs", type=int, default=4, help="A/B pairs per case")
    parser.add_argument("--only", default=None, help="comma-separated case names (default: every shared case)")
    parser.add_argument("--shared", default=None, help="the shared folder holding conformance/ (default ../shared)")
    parser.add_argument("--json", default=None, help="write every run and the summaries here")
    args = parser.parse_args(argv)
    try:
        sides = {"a": (setup_file(args.a), parse_env(args.a_env)), "b": (setup_file(args.b), parse_env(args.b_env))}
    except ValueError as error:
        parser.error(str(error))
    shared = bench_live.shared_dir(args.shared)
    if shared is None:
        parser.error("no shared conformance folder (looked for --shared, $COSTMAP_SHARED and ../shared)")
    cases_dir = os.path.join(shared, "conformance", "cases")
    cases = sorted(d for d in os.listdir(cases_dir) if os.path.isfile(os.path.join(cases_dir, d, "params.yaml")))
    if args.only:
        wanted = args.only.split(",")
        unknown = sorted(set(wanted) - set(cases))
        if unknown:
            parser.error("no such case: %s (the cases: %s)" % (", ".join(unknown), ", ".join(cases)))
        cases = [c for c in cases if c in wanted]

    for name, (setup, env) in sorted(sides.items()):
        print("%s: %s%s" % (name.upper(), setup, "".join(" %s=%s" % item for item in sorted(env.items()))))
    results = {}
    for case in cases:
        out_root = os.path.join(common.REPO, "build", "bench", "ab", case)
        for name, (setup, env) in sorted(sides.items()):
            _one_run(shared, case, os.path.join(out_root, name + "_warm"), setup, env)  # untimed
        runs = {"a": [], "b": []}
        for k in range(args.pairs):
            for name in ("a", "b"):
                setup, env = sides[name]
                run = _one_run(shared, case, os.path.join(out_root, "%s%d" % (name, k)), setup, env)
                runs[name].append(run)
                print("%s %s%d: %s" % (case, name.upper(), k + 1, _describe(run)))
                sys.stdout.flush()
        summary = summarize([r["tick_ms"] for r in runs["a"]], [r["tick_ms"] for r in runs["b"]])
        summary["identical"] = all(r["identical"] for side in runs.values() for r in side)
        results[case] = {"runs": runs, "summary": summary}

    print()
    print("| case | A ms per tick (runs' range) | B ms per tick (runs' range) | change | pairs with B lower "
          "| all runs identical |")
    print("|---|---|---|---|---|---|")
    for case in cases:
        s = results[case]["summary"]
        if not s["pairs"]:
            print("| %s | FAILED | FAILED | | 0 of 0 | %s |" % (case, "yes" if s["identical"] else "no"))
            continue
        print("| %s | %.3f (%.3f-%.3f) | %.3f (%.3f-%.3f) | %+.1f %% | %d of %d | %s |"
              % (case, s["a"], s["a_range"][0], s["a_range"][1], s["b"], s["b_range"][0], s["b_range"][1],
                 100.0 * s["change"], s["b_better"], s["pairs"], "yes" if s["identical"] else "no"))
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"a": {"setup": sides["a"][0], "env": sides["a"][1]},
                       "b": {"setup": sides["b"][0], "env": sides["b"][1]}, "cases": results}, handle, indent=1)
    return 0 if all(r["summary"]["identical"] and r["summary"]["pairs"] for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
