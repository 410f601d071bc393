"""Offline replay: run a costmap over a bag in bag time, with no ROS master.

The same Costmap2DROS and layer code as the live node runs on a ReplayHost:
parameters from a rosparam YAML file, topics on an in-memory bus, transforms
in a real tf2 BufferCore (the same library the C++ node uses, so lookups
interpolate identically), and a clock that only moves when the replay says.

The schedule mirrors the lockstep player of the conformance cases: latched
topics first (the map, static tf), a pre-roll in which the robot stands at its
first pose, then update cycles at the ticks T0 + k / update_frequency; before
each tick every bag message stamped at or before it is delivered, tf first.

    rosrun costmap_2d_py replay --params P.yaml --bag B.bag --out DIR

Several bags (several --bag, or a glob), and --compare, run on a Dask
cluster: tools/fleet.py.

The schedule and the outputs are here; the host (tf2's buffer, the bus) is
ros/replay_host.py and the bag reading ros/bag_io.py.
"""

import argparse
import json
import math
import os
import sys

import numpy as np
import yaml

from ..host import ParamStore
from ..ros.bag_io import read_bag_events
from ..ros import costmap_2d_ros
from ..ros.publisher import translate_costs
from ..ros.replay_host import TF_TOPICS, ReplayHost
from .render import write_png

NS_PER_S = 10 ** 9
# how long before T0 the pre-roll runs (the lockstep player's pre-roll_s)
PREROLL_S = 120


# --------------------------------------------------------------------------
# Inputs


def load_params_yaml(path):
    """A rosparam YAML file -> dict (safe loader only)."""
    with open(path) as handle:
        data = yaml.safe_load(handle)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError("%s: the top level of a parameter file must be a mapping" % path)
    return data


# --------------------------------------------------------------------------
# The replay


class BagReplay:
    """Drive one Costmap2DROS over a bag, tick by tick.

    params: the parameter tree (a dict as a rosparam YAML file holds it);
    the costmap lives at /<node_name>/<costmap_name>.
    """

    def __init__(self, params, events, node_name="costmap_node", costmap_name="costmap",
                 preroll_cycles=3, log_sink=None):
        self.node_name = node_name
        self.costmap_name = costmap_name
        self.events = events
        self.preroll_cycles = preroll_cycles
        self.host = ReplayHost("/" + node_name, params=ParamStore(params))
        self.costmap_ns = "/%s/%s" % (node_name, costmap_name)
        self.update_frequency = float(self.host.params.get(self.costmap_ns + "/update_frequency", 5.0))
        if not self.update_frequency > 0.0:
            raise ValueError("update_frequency must be > 0 for a replay (got %r)" % self.update_frequency)
        self.cycle_ns = int(round(NS_PER_S / self.update_frequency))
        self.costmap_ros = None
        self.preroll_ticks = 0  # cycles of the pre-roll
        self.ticks_done = 0  # cycles run, the pre-roll's included
        self._log_sink = log_sink

    # clock -----------------------------------------------------------------
    def _set_clock_ns(self, t_ns):
        self.host.set_time(t_ns / 1e9)

    def _deliver(self, topic, msg, latched=False):
        self.host.deliver(topic, msg, latched)

    def run(self, progress=False, on_cycle=None):
        """Replay the whole bag; returns the Costmap2DROS. on_cycle(tick_ns,
        costmap_ros), when given, is called after every cycle (it must not
        change the costmap)."""
        events = self.events
        if not events:
            raise ValueError("the bag holds no messages")
        t0_ns = min(t for t, topic, _, latched in events if not latched) if any(
            not e[3] for e in events) else events[0][0]
        t_last_ns = max(t for t, _, _, _ in events)

        # Latched topics: their first message is there before the node starts.
        pending = []
        seen = set()
        for index, (t_ns, topic, msg, latched) in enumerate(events):
            if latched and topic not in seen:
                self._deliver(topic, msg, latched=True)
            else:
                pending.append(index)
            seen.add(topic)

        first_tf = self.host.first_transforms(self.events, t0_ns)
        # The pre-roll runs long before the bag, as the lockstep player's does
        # (its clock starts PREROLL_S before T0); then the clock jumps to
        # T0 - 3 cycles. What the publisher accumulates and when it last
        # published then carry over as they did for the C++ node: with a
        # publish_frequency below update_frequency, the first publication of
        # the lockstep is the cycle at the jump, its window that cycle's.
        jump_ns = t0_ns - 3 * self.cycle_ns
        start_ns = t0_ns - PREROLL_S * NS_PER_S
        self._set_clock_ns(start_ns)
        self.host.hold_transforms(first_tf, start_ns)
        self.costmap_ros = costmap_2d_ros.Costmap2DROS(self.costmap_name, self.host, wait_for_transform=False)

        # Pre-roll: at least preroll_cycles cycles, and on until one of them
        # publishes, so that no start-up window (the static map's first
        # passes) is still pending when the lockstep starts: the live node's
        # pre-roll lasts until the player is ready, many cycles.
        k = 0
        while True:
            k += 1
            tick = start_ns + k * self.cycle_ns
            self.host.hold_transforms(first_tf, tick)
            self._set_clock_ns(tick)
            self.costmap_ros.update_map()
            published = self.costmap_ros.publish_step()
            self.preroll_ticks = k
            self.ticks_done += 1
            if k >= self.preroll_cycles and (published or self.costmap_ros.publish_cycle_ns <= 0):
                break
            if tick + self.cycle_ns >= jump_ns:
                raise ValueError("the pre-roll found no publication within %d s" % PREROLL_S)

        ticks = list(range(jump_ns, t0_ns, self.cycle_ns))
        n_end = int(math.ceil((t_last_ns - t0_ns) / float(self.cycle_ns)))
        ticks += [t0_ns + n * self.cycle_ns for n in range(0, n_end + 1)]

        bar = None
        if progress:
            try:
                from tqdm import tqdm

                bar = tqdm(total=len(ticks), unit="tick", desc="replay")
            except ImportError:
                bar = None

        next_event = 0
        for tick in ticks:
            if tick < t0_ns:
                self.host.hold_transforms(first_tf, tick)
            batch = []
            while next_event < len(pending) and events[pending[next_event]][0] <= tick:
                batch.append(events[pending[next_event]])
                next_event += 1
            for t_ns, topic, msg, latched in batch:
                if topic in TF_TOPICS:
                    self._deliver(topic, msg)
            for t_ns, topic, msg, latched in batch:
                if topic not in TF_TOPICS:
                    self._deliver(topic, msg)
            self._set_clock_ns(tick)
            self.costmap_ros.update_map()
            self.costmap_ros.publish_step()
            self.ticks_done += 1
            if on_cycle is not None:
                on_cycle(tick, self.costmap_ros)
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        self.final_stamp_ns = ticks[-1]
        return self.costmap_ros


# --------------------------------------------------------------------------
# Outputs


def occupancy_grid_data(costmap):
    """The master grid as the node publishes it: int8, shape (height, width)."""
    return translate_costs(costmap.char_map_view())


def grid_info(costmap, frame, stamp_ns):
    resolution = float(np.float32(costmap.get_resolution()))
    wx, wy = costmap.map_to_world(0, 0)
    return {
        "resolution": resolution,
        "origin": [wx - costmap.get_resolution() / 2, wy - costmap.get_resolution() / 2, 0.0],
        "origin_orientation": [0.0, 0.0, 0.0, 1.0],
        "width": int(costmap.get_size_in_cells_x()),
        "height": int(costmap.get_size_in_cells_y()),
        "frame": frame,
        "stamp": stamp_ns / 1e9,
        "stamp_ns": int(stamp_ns),
    }


def write_outputs(out_dir, costmap, frame, stamp_ns):
    """DIR/costmap.npy, info.json, costmap.png, costmap.yaml + costmap.pgm."""
    data = occupancy_grid_data(costmap)
    info = grid_info(costmap, frame, stamp_ns)
    write_grid_outputs(out_dir, data, info)
    return data, info


def write_grid_outputs(out_dir, data, info, footprint=None):
    """The files of write_outputs from the grid's data and info (a picture
    with `footprint`, (N, 2) metres, drawn on it when given)."""
    os.makedirs(out_dir, exist_ok=True)
    np.save(os.path.join(out_dir, "costmap.npy"), data)
    with open(os.path.join(out_dir, "info.json"), "w") as handle:
        json.dump(info, handle, indent=1)
    write_png(os.path.join(out_dir, "costmap.png"), data, info, footprint=footprint)
    _write_map_server(out_dir, data, info)


def _write_map_server(out_dir, data, info):
    """A map_server map (trinary-free 'raw' mode keeps the costs exactly)."""
    from PIL import Image

    values = data.astype(np.int16)
    pixels = np.where(values < 0, 255, values).astype(np.uint8)
    Image.fromarray(np.flipud(pixels), mode="L").save(os.path.join(out_dir, "costmap.pgm"))
    meta = {
        "image": "costmap.pgm",
        "mode": "raw",
        "resolution": info["resolution"],
        "origin": [info["origin"][0], info["origin"][1], 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    with open(os.path.join(out_dir, "costmap.yaml"), "w") as handle:
        yaml.safe_dump(meta, handle, default_flow_style=None)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("--params", help="rosparam YAML (costmap_node: costmap: ...)")
    parser.add_argument("--bag", required=True, action="append",
                        help="input bag; several --bag, or a quoted glob, replay a fleet (tools/fleet.py)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--node-name", default="costmap_node")
    parser.add_argument("--costmap", default="costmap", help="costmap name (namespace under the node)")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--compare", nargs=2, metavar=("PARAMS_A", "PARAMS_B"),
                        help="replay every bag with both configurations and compare them")
    parser.add_argument("--workers", type=int, help="worker processes of the local Dask cluster (default: cores)")
    parser.add_argument("--scheduler", help="address of an existing Dask scheduler, instead of a local cluster")
    args = parser.parse_args(argv)
    if (args.params is None) == (args.compare is None):
        parser.error("give --params, or --compare PARAMS_A PARAMS_B")

    from ..kernels import lean_cache
    from . import fleet

    lean_cache.install()  # this process's kernels come from the cache: keep them lean, as the node does
    try:
        bags = fleet.expand_bags(args.bag)
    except ValueError as exc:
        parser.error(str(exc))
    if len(bags) > 1 or bags != args.bag or args.compare or args.workers or args.scheduler:
        return fleet.main_fleet(args, bags, load_params_yaml)

    params = load_params_yaml(args.params)
    events = read_bag_events(bags[0])
    replay = BagReplay(params, events, node_name=args.node_name, costmap_name=args.costmap)
    costmap_ros = replay.run(progress=not args.no_progress)
    layered = costmap_ros.get_layered_costmap()
    data, info = write_outputs(args.out, layered.get_costmap(), layered.get_global_frame_id(),
                               replay.final_stamp_ns)
    for level, text in replay.host.logs:
        if level in ("warn", "error", "fatal"):
            sys.stderr.write("[%s] %s\n" % (level.upper(), text))
    print("replayed %d ticks; grid %dx%d at %.3f m in %s -> %s"
          % (replay.ticks_done, info["width"], info["height"], info["resolution"], info["frame"], args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
