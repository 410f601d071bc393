"""Offline replay at fleet scale: many bags on a Dask cluster, a summary row and a picture per bag, and what-if comparisons of two configurations.

    rosrun costmap_2d_py replay --params P.yaml --bag 'logs/*.bag' --out DIR
    rosrun costmap_2d_py replay --compare A.yaml B.yaml --bag a.bag --bag b.bag --out DIR

Each bag (each bag and configuration, with --compare) is one task, run by
replay_bag_task: tools/replay.py's BagReplay, unchanged, so a bag's grid is
the one a single `replay` gives, cell for cell. Around it the task follows
the robot: after every update cycle, the footprint at the robot's pose (from
tf) and the highest cost on its outline.

The cluster is a dask.distributed LocalCluster on 127.0.0.1 (one worker
process per core, one thread each, no dashboard) unless a scheduler address
is given. A bag that cannot be read (corrupt, truncated, not a bag) is
reported by name with its error; a bag whose worker process dies is tried
again (the LocalCluster's nanny starts a fresh worker), twice by default,
then reported; the other bags finish either way.
"""

import csv
import glob
import io
import logging
import os
import sys
import time

import numpy as np

from ..collision import FootprintCollisionChecker
from ..cost_values import FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION

# --------------------------------------------------------------------------
# Cost classes (from cost_values.py)

CLASS_NAMES = ("free", "cost", "inscribed", "lethal", "unknown")
FREE, COST, INSCRIBED, LETHAL, UNKNOWN = range(5)
# severity order of the known classes; unknown stands apart
_RANK = np.array([0, 1, 2, 3, -1], dtype=np.int8)


def _class_table():
    table = np.full(256, COST, dtype=np.uint8)
    table[FREE_SPACE] = FREE
    table[INSCRIBED_INFLATED_OBSTACLE] = INSCRIBED
    table[LETHAL_OBSTACLE] = LETHAL
    table[NO_INFORMATION] = UNKNOWN
    return table  # 1 .. MAX_NON_OBSTACLE (the one below inscribed) stay "cost"


CLASS_OF_COST = _class_table()


def cost_classes(costs):
    """uint8 costs (any shape) -> uint8 class codes (FREE .. UNKNOWN): free
    FREE_SPACE, cost 1..MAX_NON_OBSTACLE, inscribed, lethal, unknown
    NO_INFORMATION."""
    costs = np.asarray(costs)
    if costs.dtype != np.uint8:
        raise ValueError("costs must be uint8, got %s" % costs.dtype)
    return CLASS_OF_COST[costs]


# --------------------------------------------------------------------------
# The footprint along the path


def footprint_cost(costmap, footprint):
    """The cost of `footprint` ((N, 2) metres in the costmap's frame) on
    `costmap` (a Costmap2D) by Nav2's rule (collision.FootprintCollisionChecker):
    the outline's highest cost, LETHAL_OBSTACLE when a vertex lies off the
    grid. Returns an int 0..255."""
    return int(FootprintCollisionChecker(costmap).footprint_cost(footprint))


class PathRecorder:
    """on_cycle hook for BagReplay.run: per cycle (tick_ns, x, y, yaw,
    footprint cost) of the robot in the global frame; cycles without a pose
    are left out. The footprint where the cost was highest is kept."""

    def __init__(self):
        self.rows = []
        self.worst_footprint = None
        self._worst = -1

    def __call__(self, tick_ns, costmap_ros):
        pose = costmap_ros.get_robot_pose()
        if pose is None:
            return
        footprint = costmap_ros.get_oriented_footprint()
        cost = footprint_cost(costmap_ros.get_layered_costmap().get_costmap(), footprint)
        self.rows.append((tick_ns, pose[0], pose[1], pose[2], cost))
        if cost > self._worst:
            self._worst = cost
            self.worst_footprint = np.asarray(footprint, dtype=np.float64)[:, :2].copy()

    def array(self):
        """(M, 5) float64: tick_ns, x, y, yaw, cost."""
        return np.array(self.rows, dtype=np.float64).reshape(-1, 5)


# --------------------------------------------------------------------------
# One task


def replay_bag_task(bag_path, params, node_name="costmap_node", costmap_name="costmap", exit_for_test=False):
    """Replay one bag (run on a worker). Returns a dict: bag, ok, error,
    costs (uint8 (h, w), the master grid at the end), info (replay.grid_info),
    path ((M, 5): tick_ns, x, y, yaw, footprint cost, from the cycle at
    T0 - 3 cycles on: the pre-roll's cycles, long before the bag, are not
    on it), worst_footprint, cycles (all, the pre-roll's included),
    preroll_cycles, start_ns (the bag's first message), duration_s (last -
    first message), time_s (this task's wall time), warnings ([(level, text)] the costmap logged at warn and above).

    exit_for_test: the worker process exits at once (a test's dying worker)."""
    if exit_for_test:
        os._exit(70)
    from ..kernels import lean_cache
    from ..ros.bag_io import read_bag_events
    from . import replay

    lean_cache.install()  # a worker's kernels come from the cache: keep them lean, as the node does

    started = time.perf_counter()
    result = {"bag": bag_path, "ok": False, "error": None}
    try:
        events = read_bag_events(bag_path)
        if not events:
            raise ValueError("the bag holds no messages")
        stamps = [e[0] for e in events]
        run = replay.BagReplay(params, events, node_name=node_name, costmap_name=costmap_name)
        recorder = PathRecorder()
        costmap_ros = run.run(on_cycle=recorder)
        layered = costmap_ros.get_layered_costmap()
        costmap = layered.get_costmap()
        result.update(
            ok=True,
            costs=np.array(costmap.char_map_view(), dtype=np.uint8),
            info=replay.grid_info(costmap, layered.get_global_frame_id(), run.final_stamp_ns),
            path=recorder.array(),
            worst_footprint=recorder.worst_footprint,
            cycles=run.ticks_done,
            preroll_cycles=run.preroll_ticks,
            start_ns=min(stamps),
            duration_s=(max(stamps) - min(stamps)) / 1e9,
            warnings=[(level, text) for level, text in run.host.logs if level in ("warn", "error", "fatal")],
        )
    except Exception as exc:  # a bad bag is a row of the report, not the end of the run
        result["error"] = _error_text(exc)
    result["time_s"] = time.perf_counter() - started
    return result


def _error_text(exc):
    """`Type: first line of the message` (the type alone when there is none)."""
    text = str(exc).strip()
    return "%s: %s" % (type(exc).__name__, text.splitlines()[0]) if text else type(exc).__name__


# --------------------------------------------------------------------------
# The cluster


def expand_bags(patterns):
    """--bag values -> bag paths, in the order given: a value with a glob
    wildcard becomes its sorted matches (none: ValueError), others stay."""
    bags = []
    for pattern in patterns:
        if glob.has_magic(pattern):
            matches = sorted(glob.glob(pattern))
            if not matches:
                raise ValueError("--bag %s matches no file" % pattern)
            bags.extend(matches)
        else:
            bags.append(pattern)
    return bags


def bag_labels(bags):
    """A unique folder name per bag: its file name without .bag, with _2,
    _3 ... where two bags share one."""
    labels, seen = [], {}
    for path in bags:
        stem = os.path.splitext(os.path.basename(path))[0] or "bag"
        seen[stem] = seen.get(stem, 0) + 1
        labels.append(stem if seen[stem] == 1 else "%s_%d" % (stem, seen[stem]))
    return labels


class Cluster:
    """A dask.distributed Client: on a LocalCluster bound to 127.0.0.1 with
    `workers` processes (default: one per core) of one thread, no dashboard,
    numba's cache dir (NUMBA_CACHE_DIR) passed on; or on the scheduler at
    `scheduler` (its workers keep their own settings). allowed_failures: how
    many times the scheduler lets a task lose its worker before it gives up
    on it (run_tasks then submits it again, up to its worker_retries)."""

    def __init__(self, workers=None, scheduler=None, allowed_failures=0):
        import dask
        from distributed import Client, LocalCluster

        self.cluster = None
        dask.config.set({"distributed.scheduler.allowed-failures": int(allowed_failures)})
        if scheduler:
            self.client = Client(scheduler)
            return
        workers = int(workers or os.cpu_count() or 1)
        if workers < 1:
            raise ValueError("--workers must be >= 1, got %d" % workers)
        env = {"NUMBA_CACHE_DIR": os.environ["NUMBA_CACHE_DIR"]} if "NUMBA_CACHE_DIR" in os.environ else {}
        # No dashboard; the scheduler's small HTTP server (health, metrics)
        # cannot be switched off: it listens on loopback, on a free port.
        self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                    dashboard_address=None, silence_logs=logging.ERROR, env=env,
                                    scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
        self.client = Client(self.cluster)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_tasks(client, jobs, progress=True, worker_retries=2, exit_for_test=()):
    """jobs: [(bag, params, node_name, costmap_name)] -> results in job
    order (replay_bag_task's dicts).

    No more tasks are out than the cluster has threads, so a worker that
    dies takes only the task it was running with it; that task is submitted
    again, `worker_retries` times, then becomes an error result naming the
    bag. exit_for_test: bag paths whose task makes its worker exit (tests)."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    slots = max(1, sum(client.nthreads().values()))
    results = [None] * len(jobs)
    attempts = [0] * len(jobs)
    job_of = {}
    waiting = list(range(len(jobs)))[::-1]
    running = as_completed()

    def submit(i):
        bag, params, node_name, costmap_name = jobs[i]
        attempts[i] += 1
        future = client.submit(replay_bag_task, bag, params, node_name, costmap_name, bag in exit_for_test,
                               pure=False, retries=0)
        job_of[future.key] = i
        running.add(future)

    for _ in range(min(slots, len(waiting))):
        submit(waiting.pop())
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="bag", desc="replay", file=sys.stderr)
    for future in running:
        i = job_of.pop(future.key)
        try:
            results[i] = future.result()
        except KilledWorker as exc:
            if attempts[i] <= worker_retries:
                future.release()
                submit(i)
                continue
            results[i] = {"bag": jobs[i][0], "ok": False, "time_s": float("nan"),
                          "error": "its worker died %d times (KilledWorker: %s)" % (attempts[i], exc)}
        except Exception as exc:  # the task could not run at all
            results[i] = {"bag": jobs[i][0], "ok": False, "time_s": float("nan"), "error": _error_text(exc)}
        future.release()
        if waiting:
            submit(waiting.pop())
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return results


def run_fleet(bags, params, node_name="costmap_node", costmap_name="costmap", workers=None, scheduler=None,
              progress=True, worker_retries=2, client=None):
    """Replay every bag with `params` on a new cluster (or on `client`'s):
    results in bag order."""
    jobs = [(bag, params, node_name, costmap_name) for bag in bags]
    if client is not None:
        return run_tasks(client, jobs, progress, worker_retries)
    with Cluster(workers, scheduler) as cluster:
        return run_tasks(cluster.client, jobs, progress, worker_retries)


def run_compare(bags, params_a, params_b, node_name="costmap_node", costmap_name="costmap", workers=None,
                scheduler=None, progress=True, worker_retries=2, client=None):
    """Both configurations over every bag: [(result_a, result_b)] in bag order."""
    jobs = [(bag, params, node_name, costmap_name) for bag in bags for params in (params_a, params_b)]
    if client is not None:
        results = run_tasks(client, jobs, progress, worker_retries)
    else:
        with Cluster(workers, scheduler) as cluster:
            results = run_tasks(cluster.client, jobs, progress, worker_retries)
    return list(zip(results[0::2], results[1::2]))


# --------------------------------------------------------------------------
# Summaries

SUMMARY_COLUMNS = ("bag", "status", "duration_s", "cycles", "width", "height", "resolution", "lethal", "inscribed",
                   "unknown", "max_footprint_cost", "max_footprint_cost_at_s", "time_s", "error")


def summary_row(label, result):
    """One bag's row (SUMMARY_COLUMNS): counts of the end grid, the highest
    footprint cost along the path and when (seconds after the bag's first
    message; the first after it where several cycles share the highest)."""
    row = dict.fromkeys(SUMMARY_COLUMNS, "")
    row.update(bag=label, status="ok" if result["ok"] else "error", time_s=round(result["time_s"], 3),
               error=result.get("error") or "")
    if not result["ok"]:
        return row
    costs, info, path = result["costs"], result["info"], result["path"]
    row.update(duration_s=round(result["duration_s"], 3), cycles=result["cycles"], width=info["width"],
               height=info["height"], resolution=round(info["resolution"], 6),
               lethal=int(np.count_nonzero(costs == LETHAL_OBSTACLE)),
               inscribed=int(np.count_nonzero(costs == INSCRIBED_INFLATED_OBSTACLE)),
               unknown=int(np.count_nonzero(costs == NO_INFORMATION)))
    if len(path):
        worst = int(np.argmax(path[:, 4]))
        row.update(max_footprint_cost=int(path[worst, 4]),
                   max_footprint_cost_at_s=round((path[worst, 0] - result["start_ns"]) / 1e9, 3))
    return row


def write_table(rows, columns, csv_path, md_path):
    """The rows as CSV and as a markdown table; returns the markdown text."""
    with open(csv_path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    text = io.StringIO()
    text.write("| " + " | ".join(columns) + " |\n")
    text.write("|" + " --- |" * len(columns) + "\n")
    for row in rows:
        text.write("| " + " | ".join(str(row[c]).replace("|", "\\|") for c in columns) + " |\n")
    with open(md_path, "w") as handle:
        handle.write(text.getvalue())
    return text.getvalue()


def write_bag_outputs(out_dir, result):
    """out_dir/costmap.npy, info.json, costmap.png (the footprint where its
    cost was highest drawn on it), costmap.yaml/.pgm, path.csv."""
    from ..ros.publisher import translate_costs
    from .replay import write_grid_outputs

    data = translate_costs(result["costs"])
    write_grid_outputs(out_dir, data, result["info"], footprint=result["worst_footprint"])
    path = result["path"]
    with open(os.path.join(out_dir, "path.csv"), "w") as handle:
        handle.write("t_s,x,y,yaw,footprint_cost\n")
        for t_ns, x, y, yaw, cost in path:
            handle.write("%.9f,%.6f,%.6f,%.6f,%d\n" % (t_ns / 1e9, x, y, yaw, int(cost)))
    return data


# --------------------------------------------------------------------------
# Comparisons

COMPARE_COLUMNS = ("bag", "status", "cycles", "changed_cells", "more_severe", "less_severe", "unknown_changed",
                   "transitions", "crossings_inscribed", "crossings_lethal", "max_footprint_cost_a",
                   "max_footprint_cost_b", "error")


def class_changes(costs_a, costs_b):
    """(5, 5) int64: [i, j] = cells of class i in A and class j in B."""
    if costs_a.shape != costs_b.shape:
        raise ValueError("the grids differ in size: %s and %s" % (costs_a.shape, costs_b.shape))
    ca = cost_classes(costs_a).astype(np.int64).ravel()
    cb = cost_classes(costs_b).astype(np.int64).ravel()
    return np.bincount(ca * 5 + cb, minlength=25).reshape(5, 5)


def footprint_level(costs):
    """0 below inscribed, 1 inscribed, 2 lethal (unknown counts as 0)."""
    costs = np.asarray(costs)
    return np.where(costs == LETHAL_OBSTACLE, 2, np.where(costs == INSCRIBED_INFLATED_OBSTACLE, 1, 0))


def path_crossings(path_a, path_b):
    """The cycles (matched by tick) where the footprint reached inscribed
    (or lethal) in one configuration and not in the other:
    [(tick_ns, x, y, cost_a, cost_b, "inscribed" | "lethal")]; a cycle
    whose lethal-ness differs is "lethal", else one whose inscribed-or-worse
    differs is "inscribed"."""
    ticks, ia, ib = np.intersect1d(path_a[:, 0].astype(np.int64), path_b[:, 0].astype(np.int64),
                                   return_indices=True)
    la, lb = footprint_level(path_a[ia, 4]), footprint_level(path_b[ib, 4])
    lethal = (la == 2) != (lb == 2)
    inscribed = ~lethal & ((la >= 1) != (lb >= 1))
    out = []
    for k in np.nonzero(lethal | inscribed)[0]:
        out.append((int(ticks[k]), float(path_a[ia[k], 1]), float(path_a[ia[k], 2]), int(path_a[ia[k], 4]),
                    int(path_b[ib[k], 4]), "lethal" if lethal[k] else "inscribed"))
    return out


def compare_row(label, result_a, result_b):
    """One bag's comparison (COMPARE_COLUMNS) and its details:
    (row, changes (5, 5) or None, crossings)."""
    row = dict.fromkeys(COMPARE_COLUMNS, "")
    row["bag"] = label
    errors = ["%s: %s" % (name, r["error"]) for name, r in (("A", result_a), ("B", result_b)) if not r["ok"]]
    if errors:
        row.update(status="error", error="; ".join(errors))
        return row, None, []
    geometry = ("width", "height", "resolution", "origin")
    if any(result_a["info"][k] != result_b["info"][k] for k in geometry):
        row.update(status="error", error="the two grids differ in size, resolution or origin")
        return row, None, []
    changes = class_changes(result_a["costs"], result_b["costs"])
    off = changes.copy()
    np.fill_diagonal(off, 0)
    ra, rb = np.meshgrid(_RANK, _RANK, indexing="ij")
    known = (ra >= 0) & (rb >= 0)
    crossings = path_crossings(result_a["path"], result_b["path"])
    row.update(
        status="ok", cycles=result_a["cycles"], changed_cells=int(off.sum()),
        more_severe=int(off[known & (rb > ra)].sum()), less_severe=int(off[known & (rb < ra)].sum()),
        unknown_changed=int(off[~known].sum()),
        transitions="; ".join("%s->%s %d" % (CLASS_NAMES[i], CLASS_NAMES[j], off[i, j])
                              for i in range(5) for j in range(5) if off[i, j]),
        crossings_inscribed=sum(1 for c in crossings if c[5] == "inscribed"),
        crossings_lethal=sum(1 for c in crossings if c[5] == "lethal"),
        max_footprint_cost_a=int(result_a["path"][:, 4].max()) if len(result_a["path"]) else "",
        max_footprint_cost_b=int(result_b["path"][:, 4].max()) if len(result_b["path"]) else "")
    return row, changes, crossings


# colours of the difference picture
SAME_SHADE = 0.25  # unchanged cells: A's colour faded to a quarter towards white
MORE_SEVERE_RGB = (220, 0, 0)
LESS_SEVERE_RGB = (0, 90, 230)
UNKNOWN_CHANGED_RGB = (255, 160, 0)
PATH_RGB = (90, 90, 90)
CROSSING_RGB = {"inscribed": (0, 170, 170), "lethal": (170, 0, 170)}


def difference_image(result_a, result_b, crossings, max_px=1200):
    """A PIL picture: A's grid faded where the class is the same in B; red
    where B's class is more severe, blue where less, orange where one is
    unknown; the path in grey, the crossings as rings (cyan: inscribed,
    purple: lethal). North up, as render draws."""
    from PIL import Image, ImageDraw

    from ..ros.publisher import translate_costs
    from .render import grid_to_rgb

    ca, cb = cost_classes(result_a["costs"]), cost_classes(result_b["costs"])
    rgb = grid_to_rgb(translate_costs(result_a["costs"])).astype(np.float64)
    rgb = 255.0 - SAME_SHADE * (255.0 - rgb)
    rank_a, rank_b = _RANK[ca], _RANK[cb]
    changed = ca != cb
    unknown = changed & ((rank_a < 0) | (rank_b < 0))
    for mask, colour in ((changed & ~unknown & (rank_b > rank_a), MORE_SEVERE_RGB),
                         (changed & ~unknown & (rank_b < rank_a), LESS_SEVERE_RGB),
                         (unknown, UNKNOWN_CHANGED_RGB)):
        rgb[mask[::-1]] = colour
    height, width = ca.shape
    scale = max(1, int(max_px // max(width, height)))
    img = Image.fromarray(rgb.astype(np.uint8), mode="RGB").resize((width * scale, height * scale), Image.NEAREST)
    draw = ImageDraw.Draw(img)
    info = result_a["info"]
    ox, oy, res = info["origin"][0], info["origin"][1], info["resolution"]

    def pixel(x, y):
        return (x - ox) / res * scale, img.size[1] - (y - oy) / res * scale

    path = result_a["path"]
    if len(path) >= 2:
        draw.line([pixel(x, y) for x, y in path[:, 1:3]], fill=PATH_RGB, width=max(1, scale // 3))
    for _, x, y, _, _, level in crossings:
        px, py = pixel(x, y)
        r = max(3, 2 * scale)
        draw.ellipse([px - r, py - r, px + r, py + r], outline=CROSSING_RGB[level], width=max(1, scale // 2))
    return img


def write_compare_outputs(out_dir, result_a, result_b, crossings):
    """out_dir/a/ and b/ (write_bag_outputs), difference.png, crossings.csv."""
    for name, result in (("a", result_a), ("b", result_b)):
        write_bag_outputs(os.path.join(out_dir, name), result)
    difference_image(result_a, result_b, crossings).save(os.path.join(out_dir, "difference.png"))
    with open(os.path.join(out_dir, "crossings.csv"), "w") as handle:
        handle.write("t_s,x,y,footprint_cost_a,footprint_cost_b,level\n")
        for t_ns, x, y, cost_a, cost_b, level in crossings:
            handle.write("%.9f,%.6f,%.6f,%d,%d,%s\n" % (t_ns / 1e9, x, y, cost_a, cost_b, level))


# --------------------------------------------------------------------------
# The command line (called by tools/replay.py's main)


def _print_warnings(label, result):
    for level, text in result.get("warnings") or []:
        sys.stderr.write("[%s] %s: %s\n" % (level.upper(), label, text))


def main_fleet(args, bags, load_params):
    """`replay` over several bags, or with --compare. Returns the exit status:
    0 when every bag replayed, 1 when any was reported as an error."""
    labels = bag_labels(bags)
    os.makedirs(args.out, exist_ok=True)
    options = dict(node_name=args.node_name, costmap_name=args.costmap, workers=args.workers,
                   scheduler=args.scheduler, progress=not args.no_progress)
    failed = []
    if args.compare:
        pairs = run_compare(bags, load_params(args.compare[0]), load_params(args.compare[1]), **options)
        rows = []
        for label, (result_a, result_b) in zip(labels, pairs):
            _print_warnings(label + " (A)", result_a)
            _print_warnings(label + " (B)", result_b)
            row, _, crossings = compare_row(label, result_a, result_b)
            rows.append(row)
            if row["status"] == "ok":
                write_compare_outputs(os.path.join(args.out, label), result_a, result_b, crossings)
            else:
                failed.append((label, row["error"]))
        write_table(rows, COMPARE_COLUMNS, os.path.join(args.out, "compare.csv"),
                    os.path.join(args.out, "compare.md"))
        what = "compared %d bags (%d changed cells, %d footprint crossings)" % (
            len(bags), sum(r["changed_cells"] or 0 for r in rows),
            sum((r["crossings_inscribed"] or 0) + (r["crossings_lethal"] or 0) for r in rows))
    else:
        results = run_fleet(bags, load_params(args.params), **options)
        rows = []
        for label, result in zip(labels, results):
            rows.append(summary_row(label, result))
            _print_warnings(label, result)
            if result["ok"]:
                write_bag_outputs(os.path.join(args.out, label), result)
            else:
                failed.append((label, result["error"]))
        write_table(rows, SUMMARY_COLUMNS, os.path.join(args.out, "summary.csv"),
                    os.path.join(args.out, "summary.md"))
        what = "replayed %d bags (%d cycles)" % (len(bags), sum(r["cycles"] or 0 for r in rows))
    for label, error in failed:
        sys.stderr.write("[ERROR] %s: %s\n" % (label, error))
    print("%s, %d failed -> %s" % (what, len(failed), args.out))
    return 1 if failed else 0
