"""Shared set-ups for the costmap filter tests: an in-memory node, a filter in a LayeredCostmap, info and mask messages.

As in Nav2's keepout_filter_test.cpp and speed_filter_test.cpp: the info
message and the mask are published latched on INFO_TOPIC and MASK_TOPIC,
the filter is created with filter_info_topic INFO_TOPIC and
transform_tolerance 0.5, and its costs are checked on a Costmap2D of its own.
"""

from types import SimpleNamespace as NS

import numpy as np

from costmap_2d_py.host import InMemoryHost, StaticTransforms
from costmap_2d_py.layered_costmap import LayeredCostmap

INFO_TOPIC = "/costmap_filter_info"
MASK_TOPIC = "/mask"
FILTER_NAME = "filter"
PRIVATE = "/costmap_node/costmap/" + FILTER_NAME


def info_message(filter_type, base, multiplier, mask_topic=MASK_TOPIC):
    """A CostmapFilterInfo; base and multiplier rounded to float32 as the message holds them."""
    return NS(header=NS(frame_id="", stamp=0.0, seq=0), type=filter_type, filter_mask_topic=mask_topic,
              base=float(np.float32(base)), multiplier=float(np.float32(multiplier)))


def mask_message(data, resolution=1.0, origin=(0.0, 0.0), frame="map"):
    """An OccupancyGrid of the (height, width) int8 `data`."""
    data = np.asarray(data, dtype=np.int8)
    height, width = data.shape
    return NS(
        header=NS(frame_id=frame, stamp=0.0, seq=0),
        info=NS(width=width, height=height, resolution=resolution,
                origin=NS(position=NS(x=origin[0], y=origin[1], z=0.0),
                          orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0))),
        data=data.ravel(),
    )


def make_filter(filter_class, global_frame="map", params=None, transforms=None):
    """(node, layered costmap, filter): the filter initialised on a fresh in-memory node."""
    node = InMemoryHost("/", transforms=transforms if transforms is not None else StaticTransforms())
    settings = {"filter_info_topic": INFO_TOPIC, "transform_tolerance": 0.5}
    settings.update(params or {})
    for key, value in settings.items():
        node.set_param(PRIVATE + "/" + key, value)
    layered = LayeredCostmap(global_frame, False, False)
    layer = filter_class()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/" + FILTER_NAME, node.child(PRIVATE), node)
    return node, layered, layer


def publish_maps(node, info, mask):
    node.publish(INFO_TOPIC, info, latch=True)
    node.publish(MASK_TOPIC, mask, latch=True)
