"""map_server's map format: read a YAML + image map as map_server publishes it, and write one as map_saver does.

Reading follows map_server (noetic: main.cpp for the YAML, image_loader.cpp
for the pixels) rule for rule, so that this package's map publisher and the
real map_server publish the same OccupancyGrid from the same files:

* the YAML (parsed with yaml.safe_load) must hold image, resolution,
  origin [x, y, yaw] (further elements are ignored), negate (an integer:
  non-zero means negate), occupied_thresh and free_thresh; mode is
  optional ("trinary" when absent; else exactly "trinary", "scale" or
  "raw"). A relative image path is relative to the YAML file's directory;
* every pixel's colour is the mean of its channels. With an alpha channel
  (RGBA, or grey + alpha, which the image library widens to RGBA) the alpha
  is left out of the mean, except in trinary mode, where map_server keeps
  it in. A palette image gives its palette *indices*, not colours, as
  map_server's image library does;
* negate: colour = 255 - colour;
* raw: the cell is the colour truncated to a byte (255 reads as -1);
* otherwise p = (255 - colour) / 255; p > occupied_thresh -> 100,
  p < free_thresh -> 0; else trinary -> -1, scale -> -1 when the pixel's
  last channel (its alpha; for an RGB image without alpha, map_server reads
  the last colour byte) is 0, else (int)(1 + 98 * (p - free_thresh) /
  (occupied_thresh - free_thresh)), i.e. 1..99;
* the image's top row becomes the grid's last row (row 0 is the bottom);
* PGM/PPM with maxval < 255 are scaled to 0..255 with integer truncation,
  v * 255 / maxval, as SDL_image does; maxval > 255 and 1-bit PBM are
  refused, as SDL_image refuses the first and reads the second as palette
  indices 0 / 1 (every pixel occupied); 16-bit PNG keeps its high byte.

Writing follows map_saver: a P5 PGM (top row first) where cells 0..25 are
254, cells >= 65 are 0 and the rest (unknown -1 included) 205, and a YAML
with negate 0, occupied_thresh 0.65, free_thresh 0.196 (so that reading it
back gives 0 / 100 / -1). mode="raw" instead writes every cell as its byte
and "mode: raw", which reads back unchanged.

Errors raise MapFormatError naming the file and the field.
"""

import math
import numbers
import os
from dataclasses import dataclass

import numpy as np
import yaml

MODES = ("trinary", "scale", "raw")

# map_saver's defaults (its --occ / --free options) and the YAML it writes.
SAVER_THRESHOLD_OCCUPIED = 65
SAVER_THRESHOLD_FREE = 25
SAVER_OCCUPIED_THRESH = 0.65
SAVER_FREE_THRESH = 0.196
PIXEL_FREE, PIXEL_OCCUPIED, PIXEL_UNKNOWN = 254, 0, 205


class MapFormatError(ValueError):
    """A map that map_server would refuse (or could not read): `path` is the
    file at fault, `field` the YAML key (or "image"), `reason` what is wrong."""

    def __init__(self, path, field, reason):
        self.path = str(path)
        self.field = field
        self.reason = reason
        super().__init__("%s: %s: %s" % (self.path, field, reason))


@dataclass
class MapGrid:
    """An occupancy grid as map_server publishes it.

    data: int8 (height, width); row 0 is the bottom of the image (the
        OccupancyGrid's first row), values 0..100 and -1 (any int8 in raw mode).
    resolution: metres per cell; origin_x, origin_y: metres, the lower-left
        corner of cell (0, 0); origin_yaw: radians; frame: the frame_id.
    """

    data: np.ndarray
    resolution: float
    origin_x: float
    origin_y: float
    origin_yaw: float = 0.0
    frame: str = "map"

    @property
    def width(self):
        return int(self.data.shape[1])

    @property
    def height(self):
        return int(self.data.shape[0])

    def origin_quaternion(self):
        """(x, y, z, w) of the origin's orientation, a rotation of origin_yaw
        about z, as map_server fills info.origin.orientation."""
        half = 0.5 * self.origin_yaw
        return (0.0, 0.0, math.sin(half), math.cos(half))


@dataclass
class MapMetadata:
    """The YAML half of a map: image is an absolute path."""

    image: str
    resolution: float
    origin: tuple
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str = "trinary"


# --------------------------------------------------------------------------
# YAML


def _number(path, doc, key):
    if key not in doc:
        raise MapFormatError(path, key, "missing (map_server requires it)")
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise MapFormatError(path, key, "must be a number, got %r" % (value,))
    value = float(value)
    if not math.isfinite(value):
        raise MapFormatError(path, key, "must be finite, got %r" % (value,))
    return value


def parse_map_yaml(path):
    """The map description in the YAML file `path` -> MapMetadata.

    Raises MapFormatError (missing file, bad YAML, a missing or invalid field)."""
    path = os.fspath(path)
    try:
        with open(path) as handle:
            text = handle.read()
    except OSError as exc:
        raise MapFormatError(path, "file", "cannot be read: %s" % exc.strerror) from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MapFormatError(path, "yaml", "is not valid YAML: %s" % str(exc).replace("\n", " ")) from None
    if not isinstance(doc, dict):
        raise MapFormatError(path, "yaml", "must be a mapping of keys (image, resolution, origin, ...), got %s"
                             % type(doc).__name__)

    resolution = _number(path, doc, "resolution")
    if resolution <= 0.0:
        raise MapFormatError(path, "resolution", "must be > 0 metres per pixel, got %r" % resolution)

    if "negate" not in doc:
        raise MapFormatError(path, "negate", "missing (map_server requires it; 0 or 1)")
    negate = doc["negate"]
    # map_server reads negate as an int: true/false are refused like any other non-integer
    if isinstance(negate, bool) or not isinstance(negate, numbers.Integral):
        raise MapFormatError(path, "negate", "must be an integer (0 or 1), got %r" % (negate,))

    occupied = _number(path, doc, "occupied_thresh")
    free = _number(path, doc, "free_thresh")

    mode = doc.get("mode", "trinary")
    if mode is None:
        mode = "trinary"
    if not isinstance(mode, str) or mode not in MODES:
        raise MapFormatError(path, "mode", "must be one of %s, got %r" % (", ".join(MODES), mode))
    if mode == "scale" and occupied == free:
        raise MapFormatError(path, "occupied_thresh",
                             "equals free_thresh (%r): scale mode divides by their difference" % free)

    if "origin" not in doc:
        raise MapFormatError(path, "origin", "missing (map_server requires [x, y, yaw])")
    origin = doc["origin"]
    if not isinstance(origin, (list, tuple)) or len(origin) < 3:
        raise MapFormatError(path, "origin", "must be a list [x, y, yaw], got %r" % (origin,))
    values = []
    for i, v in enumerate(origin[:3]):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
            raise MapFormatError(path, "origin", "element %d must be a finite number, got %r" % (i, v))
        values.append(float(v))

    if "image" not in doc:
        raise MapFormatError(path, "image", "missing (the image file of the map)")
    image = doc["image"]
    if not isinstance(image, str):
        raise MapFormatError(path, "image", "must be a file name, got %r" % (image,))
    if image == "":
        raise MapFormatError(path, "image", "cannot be an empty string")
    if not os.path.isabs(image):
        image = os.path.join(os.path.dirname(os.path.abspath(path)), image)

    return MapMetadata(image=image, resolution=resolution, origin=tuple(values), negate=bool(negate),
                       occupied_thresh=occupied, free_thresh=free, mode=mode)


# --------------------------------------------------------------------------
# Images


def _pnm_maxval(path):
    """maxval of a P2/P3/P5/P6 file (255 for anything else)."""
    with open(path, "rb") as handle:
        head = handle.read(512)
    if len(head) < 2 or head[:1] != b"P" or head[1:2] not in b"2356":
        return 255
    tokens = []
    for line in head[2:].split(b"\n"):
        tokens.extend(line.split(b"#", 1)[0].split())
        if len(tokens) >= 3:
            break
    try:
        return int(tokens[2])
    except (IndexError, ValueError):
        return 255


def read_image_channels(path):
    """The pixels of an image as map_server's image library hands them over.

    Returns (pixels, has_alpha): pixels uint8 (height, width, channels) with
    1 (grey or palette index), 3 (RGB) or 4 (RGBA) channels, top row first.
    Raises MapFormatError for an unreadable or unsupported image.
    """
    from PIL import Image, UnidentifiedImageError

    path = os.fspath(path)
    try:
        img = Image.open(path)
        img.load()
    except FileNotFoundError:
        raise MapFormatError(path, "image", "no such file") from None
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise MapFormatError(path, "image", "cannot be read as an image: %s" % exc) from None

    mode = img.mode
    fmt = img.format
    if fmt == "PPM":
        maxval = _pnm_maxval(path)
        if mode == "1":
            raise MapFormatError(path, "image", "1-bit PBM is not supported (map_server reads its pixels as "
                                 "palette indices 0/1 and marks every cell occupied); save it as an 8-bit PGM")
        if maxval > 255:
            raise MapFormatError(path, "image", "PGM/PPM maxval %d > 255 is not supported (map_server refuses "
                                 "it too); save it with 8 bits per sample" % maxval)
    else:
        maxval = 255

    if mode in ("L", "P"):
        pixels = np.asarray(img, dtype=np.uint8)[:, :, None]
        has_alpha = False
    elif mode == "1":
        # 1-bit grey PNG: libpng expands it to 0 / 255
        pixels = np.asarray(img.convert("L"), dtype=np.uint8)[:, :, None]
        has_alpha = False
    elif mode in ("I;16", "I;16B", "I;16L", "I"):
        values = np.asarray(img, dtype=np.int64)
        if values.min(initial=0) < 0 or values.max(initial=0) > 65535:
            raise MapFormatError(path, "image", "%s image with values outside 0..65535" % mode)
        # libpng's strip_16 keeps the high byte
        pixels = (values >> 8).astype(np.uint8)[:, :, None]
        has_alpha = False
    elif mode == "RGB":
        pixels = np.asarray(img, dtype=np.uint8)
        if fmt == "BMP":
            # SDL keeps BMP pixels in B, G, R byte order; only the last byte's identity matters
            pixels = pixels[:, :, ::-1]
        has_alpha = False
    elif mode in ("RGBA", "LA", "La", "RGBa", "PA"):
        pixels = np.asarray(img.convert("RGBA"), dtype=np.uint8)
        has_alpha = True
    else:
        raise MapFormatError(path, "image", "unsupported image mode %s (use grey, palette, RGB or RGBA)" % mode)

    if maxval < 255:
        # Pillow rounds v * 255 / maxval; recover v and truncate as SDL_image does
        raw = np.rint(pixels.astype(np.float64) * maxval / 255.0).astype(np.int64)
        pixels = (raw * 255 // maxval).astype(np.uint8)
    return np.ascontiguousarray(pixels), has_alpha


def pixels_to_occupancy(pixels, has_alpha, negate, occupied_thresh, free_thresh, mode="trinary"):
    """map_server's pixel rule on a whole image.

    pixels: uint8 (height, width, channels), top row first; has_alpha: the
    last channel is an alpha channel. Returns int8 (height, width) with row
    0 the *bottom* row of the image.
    """
    if mode not in MODES:
        raise ValueError("mode must be one of %s, got %r" % (MODES, mode))
    pixels = np.asarray(pixels)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if pixels.ndim != 3 or pixels.shape[2] not in (1, 2, 3, 4):
        raise ValueError("pixels must be (height, width, channels), got shape %s" % (pixels.shape,))
    n_channels = pixels.shape[2]
    avg_channels = n_channels if (mode == "trinary" or not has_alpha) else n_channels - 1
    colour_sum = pixels[:, :, :avg_channels].astype(np.int64).sum(axis=2)
    colour = colour_sum / float(avg_channels)
    if n_channels == 1:
        alpha = np.ones(colour.shape, dtype=np.int64)
    else:
        alpha = pixels[:, :, n_channels - 1].astype(np.int64)
    if negate:
        colour = 255.0 - colour

    if mode == "raw":
        value = colour.astype(np.uint8)  # (unsigned char) truncation; colour is within [0, 255]
        return np.ascontiguousarray(value.view(np.int8)[::-1])

    occ = (255.0 - colour) / 255.0
    value = np.full(colour.shape, -1, dtype=np.int16)
    if mode == "scale":
        middle = (occ <= occupied_thresh) & (occ >= free_thresh) & (alpha >= 1)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = (occ - free_thresh) / (occupied_thresh - free_thresh)
            scaled = np.trunc(1.0 + 98.0 * ratio)
        value[middle] = scaled[middle].astype(np.int16)
    value[occ < free_thresh] = 0
    value[occ > occupied_thresh] = 100
    return np.ascontiguousarray(value.astype(np.int8)[::-1])


def load_map_image(image_path, resolution, negate, occupied_thresh, free_thresh, origin=(0.0, 0.0, 0.0),
                   mode="trinary", frame="map"):
    """map_server's loadMapFromFile: the image at `image_path` -> MapGrid."""
    pixels, has_alpha = read_image_channels(image_path)
    data = pixels_to_occupancy(pixels, has_alpha, negate, occupied_thresh, free_thresh, mode)
    return MapGrid(data=data, resolution=float(resolution), origin_x=float(origin[0]),
                   origin_y=float(origin[1]), origin_yaw=float(origin[2]), frame=frame)


def load_map(path, frame="map"):
    """A map_server map (the YAML file at `path` and its image) -> MapGrid,
    exactly the OccupancyGrid map_server would publish. Raises MapFormatError."""
    meta = parse_map_yaml(path)
    try:
        return load_map_image(meta.image, meta.resolution, meta.negate, meta.occupied_thresh,
                              meta.free_thresh, meta.origin, meta.mode, frame)
    except MapFormatError as exc:
        raise MapFormatError(exc.path, exc.field, "%s (named by %s)" % (exc.reason, os.fspath(path))) from None


# --------------------------------------------------------------------------
# Writing


def occupancy_to_pixels(data, mode="trinary", threshold_occupied=SAVER_THRESHOLD_OCCUPIED,
                        threshold_free=SAVER_THRESHOLD_FREE):
    """map_saver's cell rule: int8 (height, width), row 0 at the bottom ->
    uint8 (height, width) grey pixels, top row first."""
    grid = np.asarray(data)
    if grid.ndim != 2:
        raise ValueError("data must be 2-D (height, width), got shape %s" % (grid.shape,))
    grid = grid.astype(np.int8)
    if mode == "raw":
        return np.ascontiguousarray(grid.view(np.uint8)[::-1])
    if mode != "trinary":
        raise ValueError("map_saver writes mode 'trinary' (or 'raw' here), got %r" % (mode,))
    values = grid.astype(np.int16)
    pixels = np.full(values.shape, PIXEL_UNKNOWN, dtype=np.uint8)
    pixels[values >= threshold_occupied] = PIXEL_OCCUPIED
    pixels[(values >= 0) & (values <= threshold_free)] = PIXEL_FREE
    return np.ascontiguousarray(pixels[::-1])


def save_map(yaml_path, grid, mode="trinary", threshold_occupied=SAVER_THRESHOLD_OCCUPIED,
             threshold_free=SAVER_THRESHOLD_FREE, image_name=None):
    """Write `grid` (a MapGrid) as map_saver does: `yaml_path` and, beside it,
    the PGM `image_name` (default: the YAML's name with .pgm). Returns
    (yaml_path, image_path)."""
    from PIL import Image

    yaml_path = os.fspath(yaml_path)
    if image_name is None:
        image_name = os.path.splitext(os.path.basename(yaml_path))[0] + ".pgm"
    image_path = os.path.join(os.path.dirname(os.path.abspath(yaml_path)), image_name)
    pixels = occupancy_to_pixels(grid.data, mode, threshold_occupied, threshold_free)
    Image.fromarray(pixels, mode="L").save(image_path, format="PPM")
    lines = [
        "image: %s" % image_name,
        "resolution: %r" % float(grid.resolution),
        "origin: [%r, %r, %r]" % (float(grid.origin_x), float(grid.origin_y), float(grid.origin_yaw)),
        "negate: 0",
        "occupied_thresh: %r" % SAVER_OCCUPIED_THRESH,
        "free_thresh: %r" % SAVER_FREE_THRESH,
    ]
    if mode == "raw":
        lines.append("mode: raw")
    with open(yaml_path, "w") as handle:
        handle.write("\n".join(lines) + "\n")
    return yaml_path, image_path
