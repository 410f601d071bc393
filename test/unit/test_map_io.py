"""Tests of costmap_2d_py.map_io: map_server's YAML + image format, read and written.

testMapMode and loadValidPNG / loadInvalidFile are map_server's own tests
(map_server/test/utest.cpp, noetic) on images made here with the same
content (spectrum.png: every grey level once; testmap.png: the 10 x 10
plan of test_constants.cpp).
"""

import numpy as np
import pytest
from PIL import Image

from costmap_2d_py import map_io
from costmap_2d_py.map_io import MapFormatError, MapGrid, load_map, load_map_image, save_map

# test_constants.cpp's g_valid_image_content: lower-left pixel first
VALID_CONTENT = np.array([
    [0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
    [100, 100, 100, 100, 0, 0, 100, 100, 100, 0],
    [100, 100, 100, 100, 0, 0, 100, 100, 100, 0],
    [100, 0, 0, 0, 0, 0, 0, 0, 0, 0],
    [100, 0, 0, 0, 0, 0, 0, 0, 0, 0],
    [100, 0, 0, 0, 0, 0, 100, 100, 0, 0],
    [100, 0, 0, 0, 0, 0, 100, 100, 0, 0],
    [100, 0, 0, 0, 0, 0, 100, 100, 0, 0],
    [100, 0, 0, 0, 0, 0, 100, 100, 0, 0],
    [100, 0, 0, 0, 0, 0, 0, 0, 0, 0],
], dtype=np.int8)


def write_image(path, array, mode=None):
    Image.fromarray(np.asarray(array, dtype=np.uint8), mode=mode).save(str(path))
    return str(path)


def write_yaml(path, text):
    with open(str(path), "w") as handle:
        handle.write(text)
    return str(path)


def counts(data):
    return np.bincount(np.asarray(data).astype(np.int8).view(np.uint8).ravel(), minlength=256)


@pytest.fixture
def spectrum(tmp_path):
    return write_image(tmp_path / "spectrum.png", np.arange(256).reshape(16, 16), "L")


# -- map_server's own tests ---------------------------------------------------


def test_map_mode_trinary_scale_raw_on_the_spectrum(spectrum):
    # testMapMode: occupied 0.65, free 0.1
    trinary = counts(load_map_image(spectrum, 0.1, False, 0.65, 0.1, mode="trinary").data)
    assert (trinary[100], trinary[0], trinary[255]) == (90, 26, 140)
    assert trinary.sum() == 256

    scale = counts(load_map_image(spectrum, 0.1, False, 0.65, 0.1, mode="scale").data)
    assert (scale[100], scale[0]) == (90, 26)
    assert scale[1:100].sum() == 140

    raw = counts(load_map_image(spectrum, 0.1, False, 0.65, 0.1, mode="raw").data)
    assert (raw == 1).all()


def test_load_valid_png_flips_rows(tmp_path):
    # loadValidPNG: occupied pixels black, free white, top row of the image = last grid row
    pixels = np.where(VALID_CONTENT[::-1] == 100, 0, 255)
    path = write_image(tmp_path / "testmap.png", pixels, "L")
    grid = load_map_image(path, 0.1, False, 0.65, 0.1)
    assert grid.data.dtype == np.int8
    assert (grid.width, grid.height) == (10, 10)
    assert grid.resolution == 0.1
    np.testing.assert_array_equal(grid.data, VALID_CONTENT)


def test_load_invalid_file_raises_naming_it(tmp_path):
    missing = str(tmp_path / "foo")
    with pytest.raises(MapFormatError) as info:
        load_map_image(missing, 0.1, False, 0.65, 0.1)
    assert info.value.path == missing and info.value.field == "image"
    not_an_image = write_yaml(tmp_path / "foo.png", "hello")
    with pytest.raises(MapFormatError, match="cannot be read as an image"):
        load_map_image(not_an_image, 0.1, False, 0.65, 0.1)


# -- pixel rules ----------------------------------------------------------------


def test_threshold_edges_are_strict(tmp_path):
    # occupied_thresh and free_thresh set to exactly the p of pixels 89 and 230
    occupied = (255 - 89) / 255.0
    free = (255 - 230) / 255.0
    path = write_image(tmp_path / "edges.png", [[88, 89, 90, 229, 230, 231]], "L")
    grid = load_map_image(path, 0.05, False, occupied, free, mode="trinary")
    assert grid.data.tolist() == [[100, -1, -1, -1, -1, 0]]
    grid = load_map_image(path, 0.05, False, occupied, free, mode="scale")
    # the band's ends: p == occupied -> 1 + 98 = 99, p == free -> 1
    assert grid.data.tolist()[0][0] == 100 and grid.data.tolist()[0][1] == 99
    assert grid.data.tolist()[0][4] == 1 and grid.data.tolist()[0][5] == 0


def test_scale_values_truncate_one_plus_98_ratio(tmp_path):
    path = write_image(tmp_path / "scale.png", [[0, 128, 205, 254, 255]], "L")
    grid = load_map_image(path, 0.05, False, 0.65, 0.196, mode="scale")
    # 128: p = 127/255, 1 + 98 * (p - 0.196) / 0.454 = 66.198 -> 66; 205: 1.017 -> 1
    assert grid.data.tolist() == [[100, 66, 1, 0, 0]]
    grid = load_map_image(path, 0.05, False, 0.65, 0.196, mode="trinary")
    assert grid.data.tolist() == [[100, -1, -1, 0, 0]]


def test_negate_swaps_black_and_white(tmp_path):
    path = write_image(tmp_path / "neg.png", [[0, 255, 128]], "L")
    assert load_map_image(path, 0.05, True, 0.65, 0.196).data.tolist() == [[0, 100, -1]]
    assert load_map_image(path, 0.05, False, 0.65, 0.196).data.tolist() == [[100, 0, -1]]
    # raw takes 255 - colour as the byte: 255, 0, 127 -> -1, 0, 127
    assert load_map_image(path, 0.05, True, 0.65, 0.196, mode="raw").data.tolist() == [[-1, 0, 127]]


def test_png_with_alpha(tmp_path):
    rgba = np.array([[[0, 0, 0, 255], [255, 255, 255, 0], [128, 128, 128, 0], [128, 128, 128, 255],
                      [10, 20, 30, 0]]], dtype=np.uint8)
    path = write_image(tmp_path / "alpha.png", rgba, "RGBA")
    # trinary averages the alpha in: (0*3+255)/4 -> p 0.75 -> 100; (255*3+0)/4 -> p 0.25 -> -1;
    # 96 -> p 0.62 -> -1; 159.75 -> p 0.37 -> -1; 15 -> p 0.94 -> 100
    trinary = load_map_image(path, 0.05, False, 0.65, 0.196, mode="trinary").data
    assert trinary.tolist() == [[100, -1, -1, -1, 100]]
    # scale leaves alpha out of the mean and makes a transparent middle pixel unknown
    scale = load_map_image(path, 0.05, False, 0.65, 0.196, mode="scale").data
    assert scale.tolist() == [[100, 0, -1, 66, 100]]
    raw = load_map_image(path, 0.05, False, 0.65, 0.196, mode="raw").data
    assert raw.tolist() == [[0, -1, -128, -128, 20]]


def test_grey_alpha_png_is_read_as_rgba(tmp_path):
    la = np.array([[[128, 0], [128, 255]]], dtype=np.uint8)
    path = write_image(tmp_path / "la.png", la, "LA")
    assert load_map_image(path, 0.05, False, 0.65, 0.196, mode="scale").data.tolist() == [[-1, 66]]
    # trinary: (3 * 128 + 0) / 4 = 96 -> p 0.624 -> -1; (3 * 128 + 255) / 4 -> p 0.37 -> -1
    assert load_map_image(path, 0.05, False, 0.65, 0.196, mode="trinary").data.tolist() == [[-1, -1]]


def test_rgb_without_alpha_reads_its_last_byte_as_alpha_in_scale_mode(tmp_path):
    rgb = np.array([[[200, 200, 0], [133, 133, 134], [255, 255, 255]]], dtype=np.uint8)
    path = write_image(tmp_path / "rgb.png", rgb, "RGB")
    # mean 133.33 -> p 0.4771 -> 1 + 98 * 0.6192 = 61.68; map_server's "alpha" is the blue byte
    assert load_map_image(path, 0.05, False, 0.65, 0.196, mode="scale").data.tolist() == [[-1, 61, 0]]
    assert load_map_image(path, 0.05, False, 0.65, 0.196, mode="trinary").data.tolist() == [[-1, -1, 0]]


def test_palette_image_gives_indices(tmp_path):
    img = Image.fromarray(np.array([[0, 1, 2]], dtype=np.uint8), mode="P")
    # index 0 is white, 1 black, 2 grey: map_server sees the indices, not the colours
    img.putpalette([255, 255, 255, 0, 0, 0, 128, 128, 128] + [0] * (256 * 3 - 9))
    path = str(tmp_path / "pal.png")
    img.save(path)
    assert load_map_image(path, 0.05, False, 0.65, 0.196, mode="raw").data.tolist() == [[0, 1, 2]]
    assert load_map_image(path, 0.05, False, 0.65, 0.196).data.tolist() == [[100, 100, 100]]


def test_pgm_maxval_below_255_truncates_like_sdl(tmp_path):
    path = str(tmp_path / "small.pgm")
    with open(path, "wb") as handle:
        handle.write(b"P5\n# seven levels\n8 1\n7\n" + bytes(range(8)))
    raw = load_map_image(path, 0.05, False, 0.65, 0.196, mode="raw").data
    # v * 255 / 7 in integers (Pillow alone would round 4 to 146)
    assert (raw.view(np.uint8)).tolist() == [[0, 36, 72, 109, 145, 182, 218, 255]]


def test_pgm_maxval_above_255_and_pbm_are_refused(tmp_path):
    wide = str(tmp_path / "wide.pgm")
    with open(wide, "wb") as handle:
        handle.write(b"P5\n2 1\n1000\n" + np.array([0, 1000], dtype=">u2").tobytes())
    with pytest.raises(MapFormatError, match="maxval 1000"):
        load_map_image(wide, 0.05, False, 0.65, 0.196)
    pbm = str(tmp_path / "bits.pbm")
    with open(pbm, "wb") as handle:
        handle.write(b"P4\n8 1\n" + bytes([0b10100000]))
    with pytest.raises(MapFormatError, match="PBM"):
        load_map_image(pbm, 0.05, False, 0.65, 0.196)


def test_sixteen_bit_png_keeps_the_high_byte(tmp_path):
    img = Image.new("I;16", (3, 1))
    for x, v in enumerate((0, 0x80FF, 0xFFFF)):
        img.putpixel((x, 0), v)
    path = str(tmp_path / "deep.png")
    img.save(path)
    raw = load_map_image(path, 0.05, False, 0.65, 0.196, mode="raw").data
    assert raw.view(np.uint8).tolist() == [[0, 0x80, 0xFF]]


# -- YAML -------------------------------------------------------------------------

GOOD_YAML = """image: plan.pgm
resolution: 0.05
origin: [-10.0, -7.5, 0.25]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
"""


@pytest.fixture
def plan(tmp_path):
    pixels = np.full((3, 4), 254, dtype=np.uint8)
    pixels[0, 0] = 0  # top-left: the last grid row
    pixels[2, 3] = 205  # bottom-right: grid row 0
    write_image(tmp_path / "plan.pgm", pixels, "L")
    return tmp_path


def test_load_map_from_yaml(plan):
    grid = load_map(write_yaml(plan / "plan.yaml", GOOD_YAML))
    assert isinstance(grid, MapGrid)
    assert (grid.width, grid.height) == (4, 3)
    assert (grid.resolution, grid.origin_x, grid.origin_y, grid.origin_yaw) == (0.05, -10.0, -7.5, 0.25)
    assert grid.frame == "map"
    assert grid.data[2, 0] == 100 and grid.data[0, 3] == -1
    assert (grid.data == 0).sum() == 10
    qx, qy, qz, qw = grid.origin_quaternion()
    assert (qx, qy) == (0.0, 0.0)
    assert qz == pytest.approx(np.sin(0.125)) and qw == pytest.approx(np.cos(0.125))


def test_image_path_relative_to_the_yaml_or_absolute(plan, tmp_path, monkeypatch):
    other = tmp_path / "elsewhere"
    other.mkdir()
    monkeypatch.chdir(other)
    yaml_path = write_yaml(plan / "plan.yaml", GOOD_YAML)
    assert load_map(yaml_path).width == 4
    absolute = write_yaml(other / "abs.yaml", GOOD_YAML.replace("plan.pgm", str(plan / "plan.pgm")))
    assert load_map(absolute).height == 3


def test_mode_defaults_to_trinary_and_is_read(plan):
    assert load_map(write_yaml(plan / "a.yaml", GOOD_YAML)).data[0, 3] == -1
    raw = load_map(write_yaml(plan / "b.yaml", GOOD_YAML + "mode: raw\n"))
    assert raw.data[0, 3] == -51 and raw.data[2, 0] == 0 and raw.data[0, 0] == -2  # 205, 0, 254 as int8
    negated = load_map(write_yaml(plan / "c.yaml", GOOD_YAML.replace("negate: 0", "negate: 1")))
    assert negated.data[2, 0] == 0 and negated.data[0, 0] == 100


@pytest.mark.parametrize("edit, field, message", [
    (("resolution: 0.05\n", ""), "resolution", "missing"),
    (("resolution: 0.05", "resolution: fine"), "resolution", "must be a number"),
    (("resolution: 0.05", "resolution: 0"), "resolution", "> 0"),
    (("negate: 0", "negate: true"), "negate", "integer"),
    (("negate: 0\n", ""), "negate", "missing"),
    (("occupied_thresh: 0.65\n", ""), "occupied_thresh", "missing"),
    (("free_thresh: 0.196", "free_thresh: [0.1]"), "free_thresh", "must be a number"),
    (("free_thresh: 0.196", "free_thresh: .nan"), "free_thresh", "finite"),
    (("origin: [-10.0, -7.5, 0.25]", "origin: [1.0, 2.0]"), "origin", "[x, y, yaw]"),
    (("origin: [-10.0, -7.5, 0.25]", "origin: [1.0, two, 0]"), "origin", "element 1"),
    (("origin: [-10.0, -7.5, 0.25]\n", ""), "origin", "missing"),
    (("image: plan.pgm", "image: ''"), "image", "empty"),
    (("image: plan.pgm\n", ""), "image", "missing"),
    (("image: plan.pgm", "image: 12"), "image", "file name"),
])
def test_malformed_yaml_fields_give_clear_errors(plan, edit, field, message):
    path = write_yaml(plan / "bad.yaml", GOOD_YAML.replace(*edit))
    with pytest.raises(MapFormatError) as info:
        load_map(path)
    assert info.value.field == field
    assert info.value.path == path
    assert message in str(info.value) and path in str(info.value)


def test_invalid_mode_and_scale_with_equal_thresholds(plan):
    with pytest.raises(MapFormatError, match="mode: must be one of trinary, scale, raw, got 'Trinary'"):
        load_map(write_yaml(plan / "m.yaml", GOOD_YAML + "mode: Trinary\n"))
    equal = GOOD_YAML.replace("free_thresh: 0.196", "free_thresh: 0.65") + "mode: scale\n"
    with pytest.raises(MapFormatError, match="occupied_thresh"):
        load_map(write_yaml(plan / "e.yaml", equal))


def test_broken_yaml_and_missing_files(plan):
    with pytest.raises(MapFormatError, match="not valid YAML") as info:
        load_map(write_yaml(plan / "broken.yaml", "image: [plan.pgm\nresolution: 0.05\n"))
    assert info.value.field == "yaml"
    with pytest.raises(MapFormatError, match="must be a mapping"):
        load_map(write_yaml(plan / "list.yaml", "- image\n- resolution\n"))
    with pytest.raises(MapFormatError, match="cannot be read") as info:
        load_map(str(plan / "absent.yaml"))
    assert info.value.field == "file"
    missing_image = write_yaml(plan / "noimg.yaml", GOOD_YAML.replace("plan.pgm", "gone.pgm"))
    with pytest.raises(MapFormatError) as info:
        load_map(missing_image)
    assert info.value.path == str(plan / "gone.pgm") and info.value.field == "image"
    assert missing_image in str(info.value)


# -- writing ----------------------------------------------------------------------


def test_saver_pixel_rule():
    data = np.array([[0, 25, 26, 64], [65, 100, -1, -128]], dtype=np.int8)
    pixels = map_io.occupancy_to_pixels(data)
    # top row first: grid row 1 comes out first
    assert pixels.tolist() == [[0, 0, 205, 205], [254, 254, 205, 205]]


def test_save_then_load_trinary(tmp_path):
    data = np.array([[0, 25, 26, 64], [65, 100, -1, 50]], dtype=np.int8)
    grid = MapGrid(data, 0.1, 1.5, -2.25, 0.5)
    yaml_path, image_path = save_map(str(tmp_path / "saved.yaml"), grid)
    assert image_path == str(tmp_path / "saved.pgm")
    with open(image_path, "rb") as handle:
        assert handle.read(2) == b"P5"
    back = load_map(yaml_path)
    assert back.data.tolist() == [[0, 0, -1, -1], [100, 100, -1, -1]]
    assert (back.resolution, back.origin_x, back.origin_y, back.origin_yaw) == (0.1, 1.5, -2.25, 0.5)
    meta = map_io.parse_map_yaml(yaml_path)
    assert (meta.negate, meta.occupied_thresh, meta.free_thresh, meta.mode) == (False, 0.65, 0.196, "trinary")
    assert meta.image == image_path


def test_save_then_load_raw_is_exact(tmp_path):
    data = np.arange(-128, 128, dtype=np.int8).reshape(16, 16)
    grid = MapGrid(data, 0.05, -3.0, 4.0)
    yaml_path, _ = save_map(str(tmp_path / "raw.yaml"), grid, mode="raw")
    back = load_map(yaml_path)
    np.testing.assert_array_equal(back.data, data)
