"""The bag-replay host: an InMemoryHost whose transforms are tf2's own BufferCore, fed with recorded messages.

tools/replay.py schedules the bag; this host takes its messages: tf into
tf2 (the same library the C++ node uses, so lookups interpolate
identically), everything else onto the in-memory bus. No ROS master.
"""

import copy

import genpy
import tf2_py

from .. import host as host_mod
from ..host import InMemoryHost
from .conversions import time_from_ns, transform_from_msg

TF_TOPICS = ("/tf", "/tf_static")
NS_PER_S = 10 ** 9


def _to_time(stamp):
    """Float seconds, or anything with secs and nsecs (genpy Time, host.Stamp) -> genpy Time."""
    if hasattr(stamp, "secs") and hasattr(stamp, "nsecs"):
        return genpy.Time(stamp.secs, stamp.nsecs)
    return time_from_ns(int(round(float(stamp) * NS_PER_S)))


class Tf2Transforms:
    """A transform source over tf2_py.BufferCore (cache of `cache_time_s`)."""

    def __init__(self, cache_time_s=10.0):
        self.buffer = tf2_py.BufferCore(genpy.Duration(cache_time_s))
        # grows with every change made through add_tf_message / set_transform
        # (Host.transform_generation); one thread replays, so no lock
        self.generation = 0

    def add_tf_message(self, msg, static=False, authority="replay"):
        for ts in msg.transforms:
            self.set_transform(ts, authority, static)

    def set_transform(self, ts, authority="replay", static=False):
        if static:
            self.buffer.set_transform_static(ts, authority)
        else:
            self.buffer.set_transform(ts, authority)
        self.generation += 1

    def lookup_transform(self, target_frame, source_frame, stamp):
        try:
            ts = self.buffer.lookup_transform_core(target_frame, source_frame, _to_time(stamp))
        except tf2_py.LookupException as exc:
            raise host_mod.LookupException(str(exc))
        except tf2_py.ConnectivityException as exc:
            raise host_mod.ConnectivityException(str(exc))
        except tf2_py.ExtrapolationException as exc:
            raise host_mod.ExtrapolationException(str(exc))
        except tf2_py.TransformException as exc:
            raise host_mod.TransformException(str(exc))
        return transform_from_msg(ts)


class ReplayHost(InMemoryHost):
    """An InMemoryHost whose transforms come from a tf2 BufferCore, fed by
    `deliver` with a bag's (topic, message) pairs."""

    def __init__(self, namespace="/", params=None, cache_time_s=10.0, now=0.0):
        super().__init__(namespace, params=params, transforms=Tf2Transforms(cache_time_s), now=now)

    def transform_generation(self):
        transforms = self.transforms
        return transforms.generation if isinstance(transforms, Tf2Transforms) else None

    def deliver(self, topic, msg, latched=False):
        """A recorded message: /tf and /tf_static into tf2, the rest to the topic's subscribers."""
        if topic in TF_TOPICS:
            self.transforms.add_tf_message(msg, static=(topic == "/tf_static"))
        else:
            self.publish(topic, msg, latch=latched)

    @staticmethod
    def first_transforms(events, t0_ns):
        """The first /tf transform of every child frame among `events`
        ((t_ns, topic, msg, latched), in time order), looking no further than
        a second past t0_ns once one is found."""
        first = {}
        for t_ns, topic, msg, _ in events:
            if topic == "/tf":
                for ts in msg.transforms:
                    first.setdefault(ts.child_frame_id, ts)
            if first and t_ns > t0_ns + NS_PER_S:
                break
        return list(first.values())

    def hold_transforms(self, transforms, t_ns):
        """Put `transforms` (from first_transforms) into tf2 again, stamped t_ns:
        the robot standing at its first pose."""
        for ts in transforms:
            restamped = copy.deepcopy(ts)
            restamped.header.stamp = time_from_ns(t_ns)
            self.transforms.set_transform(restamped, "replay")
