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
"""

import argparse
import json
import math
import os
import sys

import numpy as np
import yaml

from .. import host as host_mod
from ..host import InMemoryHost, ParamStore

TF_TOPICS = ("/tf", "/tf_static")
NS_PER_S = 10 ** 9


# --------------------------------------------------------------------------
# Transforms through tf2's own buffer


def _to_time(stamp):
    """Float seconds, or anything with secs and nsecs (genpy Time, host.Stamp) -> genpy Time."""
    import genpy

    if hasattr(stamp, "secs") and hasattr(stamp, "nsecs"):
        return genpy.Time(stamp.secs, stamp.nsecs)
    ns = int(round(float(stamp) * NS_PER_S))
    return genpy.Time(ns // NS_PER_S, ns % NS_PER_S)


class Tf2Transforms:
    """A transform source over tf2_py.BufferCore (cache of `cache_time_s`)."""

    def __init__(self, cache_time_s=10.0):
        import genpy
        import tf2_py

        self._tf2 = tf2_py
        self.buffer = tf2_py.BufferCore(genpy.Duration(cache_time_s))

    def add_tf_message(self, msg, static=False, authority="replay"):
        for ts in msg.transforms:
            if static:
                self.buffer.set_transform_static(ts, authority)
            else:
                self.buffer.set_transform(ts, authority)

    def lookup_transform(self, target_frame, source_frame, stamp):
        tf2 = self._tf2
        try:
            ts = self.buffer.lookup_transform_core(target_frame, source_frame, _to_time(stamp))
        except tf2.LookupException as exc:
            raise host_mod.LookupException(str(exc))
        except tf2.ConnectivityException as exc:
            raise host_mod.ConnectivityException(str(exc))
        except tf2.ExtrapolationException as exc:
            raise host_mod.ExtrapolationException(str(exc))
        except tf2.TransformException as exc:
            raise host_mod.TransformException(str(exc))
        from .conversions import transform_from_msg

        return transform_from_msg(ts)


class ReplayHost(InMemoryHost):
    """An InMemoryHost whose transforms come from a tf2 BufferCore."""

    def __init__(self, namespace="/", params=None, cache_time_s=10.0, now=0.0):
        super().__init__(namespace, params=params, transforms=Tf2Transforms(cache_time_s), now=now)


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


def read_bag_events(bag_path):
    """Every message of a bag as (t_ns, topic, msg, latched), in record order.

    Messages are deserialized into the installed message classes (not the
    classes rosbag generates from the connection headers), so tf2 and the
    layers see the same types as from a live topic; big arrays (grids, clouds)
    come as numpy arrays through rospy.numpy_msg.
    """
    import roslib.message
    import rosbag
    from rospy.numpy_msg import numpy_msg

    numpy_types = ("nav_msgs/OccupancyGrid", "sensor_msgs/PointCloud2", "map_msgs/OccupancyGridUpdate")
    classes = {}
    events = []
    with rosbag.Bag(bag_path) as bag:
        for topic, raw, t, header in bag.read_messages(raw=True, return_connection_header=True):
            datatype, data, md5sum = raw[0], raw[1], raw[2]
            latched = header.get("latching", b"0") in (b"1", "1")
            cls = classes.get(datatype)
            if cls is None:
                cls = roslib.message.get_message_class(datatype)
                if cls is None or cls._md5sum != md5sum:
                    cls = raw[4]  # the class rosbag generated for this connection
                elif datatype in numpy_types:
                    cls = numpy_msg(cls)
                classes[datatype] = cls
            msg = cls()
            msg.deserialize(data)
            events.append((t.secs * NS_PER_S + t.nsecs, topic, msg, latched))
    return events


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
        self.ticks_done = 0
        self._log_sink = log_sink

    # clock -----------------------------------------------------------------
    def _set_clock_ns(self, t_ns):
        self.host.set_time(t_ns / 1e9)

    def _deliver(self, topic, msg, latched=False):
        if topic in TF_TOPICS:
            self.host.transforms.add_tf_message(msg, static=(topic == "/tf_static"))
        else:
            self.host.publish(topic, msg, latch=latched)

    def _first_tf(self, t0_ns):
        first = {}
        for t_ns, topic, msg, _ in self.events:
            if topic == "/tf":
                for ts in msg.transforms:
                    first.setdefault(ts.child_frame_id, ts)
            if first and t_ns > t0_ns + NS_PER_S:
                break
        return list(first.values())

    def _synth_tf(self, first_tf, t_ns):
        import copy

        import genpy

        for ts in first_tf:
            restamped = copy.deepcopy(ts)
            restamped.header.stamp = genpy.Time(t_ns // NS_PER_S, t_ns % NS_PER_S)
            self.host.transforms.buffer.set_transform(restamped, "replay")

    def run(self, progress=False):
        from .costmap_2d_ros import Costmap2DROS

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

        first_tf = self._first_tf(t0_ns)
        jump_ns = t0_ns - 3 * self.cycle_ns
        start_ns = jump_ns - self.preroll_cycles * self.cycle_ns
        self._set_clock_ns(start_ns)
        self._synth_tf(first_tf, start_ns)
        self.costmap_ros = Costmap2DROS(self.costmap_name, self.host, wait_for_transform=False)

        ticks = list(range(start_ns + self.cycle_ns, t0_ns, self.cycle_ns))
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
                self._synth_tf(first_tf, tick)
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
    from .publisher import translate_costs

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
    os.makedirs(out_dir, exist_ok=True)
    data = occupancy_grid_data(costmap)
    np.save(os.path.join(out_dir, "costmap.npy"), data)
    info = grid_info(costmap, frame, stamp_ns)
    with open(os.path.join(out_dir, "info.json"), "w") as handle:
        json.dump(info, handle, indent=1)
    try:
        from .render import write_png
    except ImportError:
        write_png = None
    if write_png is not None:
        write_png(os.path.join(out_dir, "costmap.png"), data, info)
    _write_map_server(out_dir, data, info)
    return data, info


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
    parser.add_argument("--params", required=True, help="rosparam YAML (costmap_node: costmap: ...)")
    parser.add_argument("--bag", required=True, help="input bag")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--node-name", default="costmap_node")
    parser.add_argument("--costmap", default="costmap", help="costmap name (namespace under the node)")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)

    params = load_params_yaml(args.params)
    events = read_bag_events(args.bag)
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
