"""Render an OccupancyGrid to a PNG in RViz's "costmap" palette, with a legend and a scale bar.

    rosrun costmap_2d_py render costmap.npy --out costmap.png   (info.json beside it)
    rosrun costmap_2d_py render map.yaml --out map.png           (a map_server map)
    rosrun costmap_2d_py render input.bag --topic /costmap_node/costmap/costmap --out c.png
    rosrun costmap_2d_py render --topic /move_base/local_costmap/costmap --out c.png  (live)

North is up: row 0 of the grid (the origin row) is the bottom of the picture.
A bag is read by ros/bag_io.py, a live topic by ros/grid_topic.py.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

from ..map_io import load_map

LEGEND = [
    (0, "free (0)"),
    (50, "1-98: cost"),
    (99, "inscribed (99)"),
    (100, "lethal (100)"),
    (-1, "unknown (-1)"),
]


def costmap_palette():
    """(256, 3) uint8 RGB for each int8 value taken as a byte, as RViz's costmap
    palette (value 0, fully transparent in RViz, is white here)."""
    pal = np.zeros((256, 3), dtype=np.uint8)
    pal[0] = (255, 255, 255)
    i = np.arange(1, 99)
    v = (255 * i) // 100
    pal[1:99, 0] = v
    pal[1:99, 2] = 255 - v
    pal[99] = (0, 255, 255)
    pal[100] = (255, 0, 255)
    pal[101:128] = (0, 255, 0)
    j = np.arange(128, 255)
    pal[128:255, 0] = 255
    pal[128:255, 1] = (255 * (j - 128)) // (254 - 128)
    pal[255] = (0x70, 0x89, 0x86)
    return pal


def grid_to_rgb(data):
    """int8 (height, width) grid -> (height, width, 3) uint8, north up."""
    grid = np.asarray(data)
    if grid.ndim != 2:
        raise ValueError("a grid must be 2-D (height, width), got shape %s" % (grid.shape,))
    rgb = costmap_palette()[grid.astype(np.int8).view(np.uint8)]
    return np.ascontiguousarray(rgb[::-1])


def _nice_length(metres):
    """A round scale-bar length not longer than `metres`."""
    if metres <= 0:
        return 0.0
    exp = math.floor(math.log10(metres))
    for mult in (5, 2, 1):
        cand = mult * 10 ** exp
        if cand <= metres:
            return cand
    return 10 ** exp


def render_image(data, info=None, footprint=None, max_px=1600, legend=True, paths=()):
    """A PIL image of the grid: cells scaled to fit `max_px`, an optional
    footprint polygon ((N, 2) world metres, drawn in green), optional
    `paths` ((points (N, 2) world metres, (r, g, b)) polylines), a legend and
    a scale bar. `info` holds resolution and origin (as in info.json)."""
    from PIL import Image, ImageDraw

    rgb = grid_to_rgb(data)
    height, width = rgb.shape[:2]
    scale = max(1, int(max_px // max(width, height, 1)))
    img = Image.fromarray(rgb, mode="RGB")
    if scale > 1:
        img = img.resize((width * scale, height * scale), Image.NEAREST)
    elif max(width, height) > max_px:
        factor = max_px / float(max(width, height))
        img = img.resize((max(1, int(width * factor)), max(1, int(height * factor))), Image.NEAREST)
    px_per_cell = img.size[0] / float(max(width, 1))
    draw = ImageDraw.Draw(img)
    resolution = float(info["resolution"]) if info else None
    def to_px(points):
        ox, oy = info["origin"][0], info["origin"][1]
        return [((x - ox) / resolution * px_per_cell, img.size[1] - (y - oy) / resolution * px_per_cell)
                for x, y in np.asarray(points, dtype=float).reshape(-1, 2)]

    for points, colour in paths if info else ():
        if len(points) >= 2:
            draw.line(to_px(np.asarray(points, dtype=float)[:, :2]), fill=tuple(colour), width=2)
    if footprint is not None and info:
        pts = to_px(np.asarray(footprint, dtype=float)[:, :2])
        if len(pts) >= 2:
            draw.line(pts + [pts[0]], fill=(0, 200, 0), width=2)
    if not legend:
        return img

    band = 22
    canvas = Image.new("RGB", (max(img.size[0], 520), img.size[1] + 2 * band), (255, 255, 255))
    canvas.paste(img, (0, 0))
    draw = ImageDraw.Draw(canvas)
    pal = costmap_palette()
    x = 4
    y = img.size[1] + 4
    for value, label in LEGEND:
        colour = tuple(int(c) for c in pal[np.uint8(np.int8(value))])
        draw.rectangle([x, y, x + 12, y + 12], fill=colour, outline=(0, 0, 0))
        draw.text((x + 16, y), label, fill=(0, 0, 0))
        x += 20 + 7 * len(label)
    if resolution:
        metres_across = img.size[0] / px_per_cell * resolution
        bar_m = _nice_length(metres_across / 4.0)
        bar_px = int(round(bar_m / resolution * px_per_cell))
        y = img.size[1] + band + 4
        draw.rectangle([4, y + 4, 4 + bar_px, y + 8], fill=(0, 0, 0))
        text = "%g m" % bar_m
        draw.text((10 + bar_px, y), text + "   (%d x %d cells at %.3f m)" % (width, height, resolution),
                  fill=(0, 0, 0))
    return canvas


def write_png(path, data, info=None, footprint=None, max_px=1600, paths=()):
    render_image(data, info, footprint, max_px, paths=paths).save(path)
    return path


# --------------------------------------------------------------------------
# Inputs


def load_npy(path):
    data = np.load(path, allow_pickle=False)
    info = None
    info_path = os.path.join(os.path.dirname(os.path.abspath(path)), "info.json")
    if os.path.exists(info_path):
        with open(info_path) as handle:
            info = json.load(handle)
    return data.astype(np.int8), info


def load_map_yaml(path):
    """A map_server map (YAML + image) as the OccupancyGrid map_server would publish."""
    grid = load_map(path)
    return grid.data, {"resolution": grid.resolution, "origin": [grid.origin_x, grid.origin_y, 0.0]}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="render", description=__doc__.split("\n\n")[0])
    parser.add_argument("source", nargs="?", help=".npy, map .yaml or .bag (omit to read a live topic)")
    parser.add_argument("--out", required=True, help="PNG to write")
    parser.add_argument("--topic", help="OccupancyGrid topic (bag or live)")
    parser.add_argument("--timeout", type=float, default=10.0, help="live topic wait, s")
    parser.add_argument("--max-px", type=int, default=1600)
    args = parser.parse_args(argv)

    if args.source is None:
        if not args.topic:
            parser.error("give a source file or --topic")
        from ..ros.grid_topic import wait_for_grid

        data, info = wait_for_grid(args.topic, args.timeout)
    elif args.source.endswith(".npy"):
        data, info = load_npy(args.source)
    elif args.source.endswith((".yaml", ".yml")):
        data, info = load_map_yaml(args.source)
    elif args.source.endswith(".bag"):
        if not args.topic:
            parser.error("a bag needs --topic")
        from ..ros.bag_io import last_grid

        data, info = last_grid(args.source, args.topic)
    else:
        parser.error("unknown source type: %s" % args.source)
    write_png(args.out, data, info, max_px=args.max_px)
    print("wrote %s (%d x %d cells)" % (args.out, data.shape[1], data.shape[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
