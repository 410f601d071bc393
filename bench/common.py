"""Shared pieces of the benchmark suite: timing, statistics, inputs, C++ figures, budgets and the table.

Every bench_*.py module builds a list of result rows (plain dicts, see
`row`) and hands them to `emit`, which prints a table when the module runs
alone and writes JSON when run_all.py asks for it (--json PATH). run_all.py
merges the rows of every suite into the one table `make bench` prints.

Noise: each figure is the median of several repetitions; items that are
compared with each other are run interleaved (repetition k of every item
before repetition k + 1 of any), after an untimed warm-up that compiles the
kernels or loads them from numba's cache. A row's min-max is the spread of
the repetitions.
"""

import argparse
import json
import math
import os
import statistics
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SRC = os.path.join(REPO, "src")
BENCH_DIR = os.path.join(REPO, "bench")
CONFORMANCE_DATA = os.path.join(REPO, "test", "data", "conformance")
CASES = ("static_only", "local_laser", "voxel_cloud", "pre_hydro")

if SRC not in sys.path:
    sys.path.insert(0, SRC)
# The same on-disk kernel cache as the make targets (build/numba_cache).
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(REPO, "build", "numba_cache"))


def progress(text):
    """A progress line on stderr (stdout carries only the table)."""
    sys.stderr.write("[bench] %s\n" % text)
    sys.stderr.flush()


# --------------------------------------------------------------------------
# Timing


class Sample:
    """One timed run: wall (perf_counter) and process CPU (process_time, all
    threads, numba's parallel workers included), seconds."""

    __slots__ = ("wall", "cpu")

    def __init__(self, wall, cpu):
        self.wall = wall
        self.cpu = cpu


class Timer:
    """`with Timer() as t: ...` then t.sample."""

    def __enter__(self):
        self._cpu = time.process_time()
        self._wall = time.perf_counter()
        return self

    def __exit__(self, *exc):
        wall = time.perf_counter() - self._wall
        cpu = time.process_time() - self._cpu
        self.sample = Sample(wall, cpu)
        return False


class Item:
    """A benchmark item for run_interleaved.

    prepare() (untimed) returns a state; run(state) is timed. `inner` runs
    of run(state) make one sample (the sample is their mean: for items far
    shorter than the timer's noise); prepare is called once per sample.
    repeats: this item's number of samples (default: run_interleaved's).
    """

    def __init__(self, name, run, prepare=None, inner=1, repeats=None):
        self.name = name
        self.run = run
        self.prepare = prepare if prepare is not None else (lambda: None)
        self.inner = int(inner)
        self.repeats = repeats


def run_interleaved(items, repeats, warmup=1, label=""):
    """Time every item, interleaved: round k runs every item that still
    needs samples once, in list order. `warmup` untimed rounds come first.
    Returns dict name -> [Sample] (per single run of run(state))."""
    samples = {item.name: [] for item in items}
    rounds = warmup + max(item.repeats or repeats for item in items)
    for round_index in range(rounds):
        timed = round_index >= warmup
        for item in items:
            wanted = item.repeats or repeats
            if timed and len(samples[item.name]) >= wanted:
                continue
            state = item.prepare()
            with Timer() as timer:
                for _ in range(item.inner):
                    item.run(state)
            if timed:
                samples[item.name].append(Sample(timer.sample.wall / item.inner, timer.sample.cpu / item.inner))
            state = None
        progress("%s round %d/%d%s" % (label, round_index + 1, rounds, "" if timed else " (warm-up)"))
    return samples


def median(values):
    return statistics.median(values) if values else float("nan")


def percentile(values, q):
    """Linear-interpolated percentile q in [0, 100] (numpy's default rule)."""
    if not values:
        return float("nan")
    ordered = sorted(values)
    pos = (len(ordered) - 1) * q / 100.0
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (pos - lo)


# --------------------------------------------------------------------------
# Result rows


def row(section, item, values, unit="s", metric="wall", work=None, work_unit=None, cpp=None, cpp_note="",
        budget=None, notes="", spread=None, p95=None):
    """One line of the table.

    values: the repetitions (floats, in `unit`); the row shows their median
    and min-max (or `spread` = (lo, hi) when the spread is of something else,
    e.g. of per-run medians). work / work_unit: how much one repetition
    processed (cells, points, rays), for the throughput column. cpp: the C++
    node's figure in the same unit (None when there is none). budget:
    ("ratio", limit) compares median / cpp with limit; ("max", limit) compares
    the median with an absolute limit in `unit`. p95: shown next to the median.
    """
    values = [float(v) for v in values]
    med = median(values)
    lo, hi = spread if spread is not None else ((min(values), max(values)) if values else (math.nan, math.nan))
    return {
        "section": section,
        "item": item,
        "metric": metric,
        "unit": unit,
        "n": len(values),
        "median": med,
        "min": lo,
        "max": hi,
        "p95": p95,
        "work": work,
        "work_unit": work_unit,
        "cpp": cpp,
        "cpp_note": cpp_note,
        "budget": list(budget) if budget is not None else None,
        "notes": notes,
    }


def ratio_of(r):
    if r["cpp"] is None or not r["cpp"]:
        return None
    return r["median"] / r["cpp"]


def budget_status(r):
    """'met (...)' / 'MISSED by ...' / '' for a row."""
    budget = r.get("budget")
    if not budget:
        return ""
    kind, limit = budget
    if kind == "ratio":
        ratio = ratio_of(r)
        if ratio is None or math.isnan(ratio):
            return "no C++ figure"
        if ratio <= limit:
            return "met (<= %.2fx)" % limit
        return "MISSED by %.2fx (%.0f%% over <= %.2fx)" % (ratio / limit, 100.0 * (ratio / limit - 1.0), limit)
    if kind == "max":
        value = r["median"]
        if math.isnan(value):
            return "not measured"
        if value <= limit:
            return "met (<= %s %s)" % (_num(limit), r["unit"])
        return "MISSED by %s %s (%.0f%% over <= %s %s)" % (
            _num(value - limit), r["unit"], 100.0 * (value / limit - 1.0), _num(limit), r["unit"])
    raise ValueError("unknown budget kind %r" % kind)


def _num(value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    a = abs(value)
    if a == 0:
        return "0"
    if a >= 100:
        return "%.0f" % value
    if a >= 10:
        return "%.1f" % value
    if a >= 1:
        return "%.2f" % value
    if a >= 0.01:
        return "%.3f" % value
    return "%.2g" % value


def _rate(value):
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if value >= scale:
            return "%.3g %s" % (value / scale, suffix)
    return "%.3g " % value


_SECONDS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}


def throughput(r):
    if not r.get("work") or r["unit"] not in _SECONDS or not r["median"] or math.isnan(r["median"]):
        return ""
    per_s = r["work"] / (r["median"] * _SECONDS[r["unit"]])
    return "%s%s/s" % (_rate(per_s), r["work_unit"])


TABLE_HEADER = ("section", "item", "metric", "median", "min-max", "n", "throughput", "C++", "ratio", "budget")


def table_lines(rows):
    """A Markdown table of the rows (one line each), plus the notes below it."""
    lines = ["| " + " | ".join(TABLE_HEADER) + " |", "|" + "---|" * len(TABLE_HEADER)]
    notes = []
    for r in rows:
        unit = r["unit"]
        med = "%s %s" % (_num(r["median"]), unit)
        if r.get("p95") is not None:
            med += " (p95 %s)" % _num(r["p95"])
        spread = "%s-%s" % (_num(r["min"]), _num(r["max"]))
        cpp = ""
        if r["cpp"] is not None:
            cpp = "%s %s" % (_num(r["cpp"]), unit)
            if r.get("cpp_p95") is not None:
                cpp += " (p95 %s)" % _num(r["cpp_p95"])
        ratio = ratio_of(r)
        ratio_text = "%.2fx" % ratio if ratio is not None else ""
        if r.get("cpp_p95") is not None and r.get("p95") is not None and r["cpp_p95"]:
            ratio_text += " (p95 %.2fx)" % (r["p95"] / r["cpp_p95"])
        cells = (r["section"], r["item"], r["metric"], med, spread, str(r["n"]), throughput(r), cpp, ratio_text,
                 budget_status(r))
        lines.append("| " + " | ".join(cells) + " |")
        if r.get("notes") or r.get("cpp_note"):
            text = r.get("notes", "")
            if r.get("cpp_note"):
                text = (text + "; " if text else "") + "C++: " + r["cpp_note"]
            notes.append("- %s / %s: %s" % (r["section"], r["item"], text))
    if notes:
        lines.append("")
        lines.append("Notes:")
        lines.extend(notes)
    return lines


def budget_summary_lines(rows):
    lines = []
    for r in rows:
        status = budget_status(r)
        if status:
            lines.append("- %s / %s: %s" % (r["section"], r["item"], status))
    return lines


def emit(rows, argv=None, title=""):
    """Print the table (stand-alone run) or write the rows as JSON (--json PATH)."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--json", default=None)
    args, _ = parser.parse_known_args(argv)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1)
        return
    if title:
        print("## " + title)
    print("\n".join(table_lines(rows)))


# --------------------------------------------------------------------------
# The C++ node's figures


def load_cpp_reference():
    """bench/cpp_reference.json: the C++ costmap_2d_node's figures (see its _source)."""
    with open(os.path.join(BENCH_DIR, "cpp_reference.json")) as handle:
        return json.load(handle)


# --------------------------------------------------------------------------
# Inputs


def floor_plan(size_cells=4000, resolution=0.05, seed=7):
    """A synthetic building floor plan as an occupancy grid.

    Returns int8 (size, size): 0 free, 100 occupied, -1 unknown. The
    building fills the grid but for a 1 m unknown margin; it is cut
    recursively into rooms 4-10 m wide by walls 0.1 m thick, each wall with a
    0.9 m door (two on long walls); rooms hold up to two pieces of furniture
    (filled boxes 0.3-0.8 m) and some a 0.3 m square pillar. At the
    default size about 3 % of the cells are occupied.
    """
    import numpy as np

    rng = np.random.default_rng(seed)
    grid = np.full((size_cells, size_cells), -1, dtype=np.int8)
    cells = lambda metres: max(1, int(round(metres / resolution)))  # noqa: E731
    margin = cells(1.0)
    wall = cells(0.1)
    door = cells(0.9)
    lo, hi = margin, size_cells - margin
    grid[lo:hi, lo:hi] = 0
    # outer walls
    grid[lo:lo + wall, lo:hi] = 100
    grid[hi - wall:hi, lo:hi] = 100
    grid[lo:hi, lo:lo + wall] = 100
    grid[lo:hi, hi - wall:hi] = 100

    min_room, max_room = cells(4.0), cells(10.0)
    stack = [(lo + wall, lo + wall, hi - wall, hi - wall)]  # x0, y0, x1, y1 (interior, half-open)
    rooms = []
    while stack:
        x0, y0, x1, y1 = stack.pop()
        w, h = x1 - x0, y1 - y0
        if w <= max_room and h <= max_room:
            rooms.append((x0, y0, x1, y1))
            continue
        vertical = w >= h
        span = w if vertical else h
        cut = int(rng.integers(min_room, span - min_room - wall + 1)) if span > 2 * min_room + wall else span // 2
        if vertical:
            cx = x0 + cut
            grid[y0:y1, cx:cx + wall] = 100
            for d0 in _doors(rng, y0, y1, door, h):
                grid[d0:d0 + door, cx:cx + wall] = 0
            stack.append((x0, y0, cx, y1))
            stack.append((cx + wall, y0, x1, y1))
        else:
            cy = y0 + cut
            grid[cy:cy + wall, x0:x1] = 100
            for d0 in _doors(rng, x0, x1, door, w):
                grid[cy:cy + wall, d0:d0 + door] = 0
            stack.append((x0, y0, x1, cy))
            stack.append((x0, cy + wall, x1, y1))

    lo_box, hi_box = cells(0.3), cells(0.8)
    pillar = cells(0.3)
    for x0, y0, x1, y1 in rooms:
        w, h = x1 - x0, y1 - y0
        for _ in range(int(rng.integers(0, 3))):
            bw, bh = (int(v) for v in rng.integers(lo_box, hi_box + 1, size=2))
            if w - bw - 2 * door <= 0 or h - bh - 2 * door <= 0:
                continue
            bx = x0 + door + int(rng.integers(0, w - bw - 2 * door))
            by = y0 + door + int(rng.integers(0, h - bh - 2 * door))
            grid[by:by + bh, bx:bx + bw] = 100
        if w > 2 * pillar and h > 2 * pillar and rng.random() < 0.3:
            px, py = x0 + w // 2, y0 + h // 2
            grid[py:py + pillar, px:px + pillar] = 100
    return grid


def _doors(rng, start, stop, door, length):
    """Door openings (start cells) along a wall [start, stop): one, or two on long walls."""
    n = 1 if length < 6 * door else 2
    out = []
    for k in range(n):
        seg0 = start + k * length // n
        seg1 = start + (k + 1) * length // n
        if seg1 - seg0 > door + 2:
            out.append(seg0 + 1 + int(rng.integers(0, seg1 - seg0 - door - 1)))
    return out


def occupancy_to_costs(occupancy):
    """The static layer's default interpretation (trinary, track_unknown):
    -1 -> 255, >= 100 -> 254, else 0. uint8, same shape."""
    import numpy as np

    costs = np.zeros(occupancy.shape, dtype=np.uint8)
    costs[occupancy >= 100] = 254
    costs[occupancy == -1] = 255
    return costs


def light_occupancy_grid(occupancy, resolution, origin_x, origin_y, frame_id="map", stamp=0.0):
    """A duck-typed nav_msgs/OccupancyGrid (attribute access only) for the in-memory hosts."""
    from types import SimpleNamespace as NS

    height, width = occupancy.shape
    origin = NS(position=NS(x=origin_x, y=origin_y, z=0.0), orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0))
    info = NS(map_load_time=stamp, resolution=resolution, width=width, height=height, origin=origin)
    return NS(header=NS(seq=0, stamp=stamp, frame_id=frame_id), info=info, data=occupancy.reshape(-1))


def light_laser_scan(ranges, frame_id, stamp, angle_min, angle_increment, range_min=0.05, range_max=6.0):
    """A duck-typed sensor_msgs/LaserScan; ranges float32 (N,)."""
    from types import SimpleNamespace as NS

    import numpy as np

    ranges = np.asarray(ranges, dtype=np.float32)
    return NS(header=NS(seq=0, stamp=stamp, frame_id=frame_id),
              angle_min=float(np.float32(angle_min)),
              angle_max=float(np.float32(angle_min + angle_increment * (ranges.size - 1))),
              angle_increment=float(np.float32(angle_increment)), time_increment=0.0, scan_time=0.0,
              range_min=float(np.float32(range_min)), range_max=float(np.float32(range_max)), ranges=ranges,
              intensities=np.zeros(0, dtype=np.float32))


def light_point_cloud2(points_xyz, frame_id, stamp, width=None, point_step=16):
    """A duck-typed sensor_msgs/PointCloud2 whose data are `bytes` (as genpy
    gives them): x, y, z float32 at offsets 0, 4, 8, then padding to point_step."""
    from types import SimpleNamespace as NS

    import numpy as np

    points_xyz = np.asarray(points_xyz, dtype=np.float32)
    n = points_xyz.shape[0]
    width = n if width is None else width
    height = n // width
    record = np.zeros((n, point_step // 4), dtype=np.float32)
    record[:, :3] = points_xyz
    fields = [NS(name=name, offset=4 * k, datatype=7, count=1) for k, name in enumerate("xyz")]
    return NS(header=NS(seq=0, stamp=stamp, frame_id=frame_id), height=height, width=width, fields=fields,
              is_bigendian=False, point_step=point_step, row_step=point_step * width, data=record.tobytes(),
              is_dense=False)


# --------------------------------------------------------------------------
# Process memory


def proc_status(pid="self"):
    """VmRSS / VmHWM of a process from /proc/<pid>/status, MB (None when gone)."""
    out = {}
    try:
        with open("/proc/%s/status" % pid) as handle:
            for line in handle:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    key, value = line.split(":", 1)
                    out[key] = int(value.split()[0]) / 1024.0
    except OSError:
        return None
    return out


def proc_cpu_seconds(pid):
    """utime + stime of a process (its threads included), seconds."""
    with open("/proc/%s/stat" % pid) as handle:
        text = handle.read()
    fields = text[text.rindex(")") + 2:].split()
    ticks = os.sysconf(os.sysconf_names["SC_CLK_TCK"])
    return (int(fields[11]) + int(fields[12])) / float(ticks)
