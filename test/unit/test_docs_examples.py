"""Tests of the documentation (README.md, doc/*.md) and examples/: what the pages say runs, and says the truth.

* examples/get_cost_offline.py prints the cost the docs give (136, computed
  here from the inflation formula);
* every code block that shows a file is that file, and every other Python
  block on the pages runs (offline, in a subprocess) and prints the output
  shown under it; a block that needs rospy must be a copy of a file that a
  rostest runs;
* every command in a ```sh block is either run here (the offline replay and
  render commands, rospack / rosmsg, the overlay workspace of
  writing_a_layer.md) or named with the rostest or make target that runs it;
* every `rosrun costmap_2d_py <x>` is a script in scripts/, every parameter
  in doc/parameters.md is read by the code under src/ (and the defaults and
  ranges of the dynamic_reconfigure fields are the code's), every path and
  link exists;
* the migration page's recipe (move_base's costmap fed from this node's
  topics through a static layer) gives back the costs it says.

No rospy here: ROS tools run in subprocesses.
"""

import glob
import json
import math
import os
import re
import shutil
import subprocess
from types import SimpleNamespace as Msg

import numpy as np
import pytest
import yaml

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(REPO, "src")
PY = "/usr/bin/python3"
DEVEL_SETUP = os.path.join(REPO, "build", "ws", "devel", "setup.bash")
DOC_OUT = os.path.join(REPO, "build", "docs")
PAGES = ["README.md"] + sorted(os.path.relpath(p, REPO) for p in glob.glob(os.path.join(REPO, "doc", "*.md")))

# int(252 exp(-factor (d - inscribed))): 4 cells of 0.1 m from the wall, the
# inscribed radius of the 16-gon of radius 0.2 m, cost_scaling_factor 3.
EXPECTED_OFFLINE_COST = int(252 * math.exp(-3.0 * (0.4 - 0.2 * math.cos(math.pi / 16))))
OFFLINE_LINE = "cost at (2.45, 1.05), cell (24, 10): %d" % EXPECTED_OFFLINE_COST


def read(path):
    with open(os.path.join(REPO, path)) as handle:
        return handle.read()


def env_with_src():
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + (":" + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.setdefault("NUMBA_CACHE_DIR", os.path.join(REPO, "build", "numba_cache"))
    env.setdefault("ROS_HOME", os.path.join(REPO, "build", "ros_home"))
    return env


def run(command, timeout=300, shell=False, check=True):
    result = subprocess.run(command, cwd=REPO, env=env_with_src(), capture_output=True, text=True,
                            timeout=timeout, shell=shell, executable="/bin/bash" if shell else None)
    if check:
        assert result.returncode == 0, "%s failed (%d):\n%s\n%s" % (command, result.returncode, result.stdout,
                                                                     result.stderr[-4000:])
    return result


# --------------------------------------------------------------------------
# Reading the pages


class Block:
    def __init__(self, page, lang, text, intro, after):
        self.page, self.lang, self.text, self.intro, self.after = page, lang, text, intro, after
        self.output = None  # the ```text block shown as its output ("It prints")

    def __repr__(self):
        return "%s block in %s after %r" % (self.lang or "plain", self.page, self.intro)


def blocks(page):
    """Every fenced block of a page, with the prose line before it and the prose after it."""
    lines = read(page).splitlines()
    found, prose, i = [], [], 0
    while i < len(lines):
        fence = re.match(r"^\s*```(\w*)\s*$", lines[i])
        if not fence:
            prose.append(lines[i])
            i += 1
            continue
        indent = len(lines[i]) - len(lines[i].lstrip())
        body, i = [], i + 1
        while not re.match(r"^\s*```\s*$", lines[i]):
            body.append(lines[i][indent:])
            i += 1
        i += 1
        intro = next((p.strip() for p in reversed(prose) if p.strip()), "")
        if found:
            found[-1].after = " ".join(p.strip() for p in prose if p.strip())
        found.append(Block(page, fence.group(1), "\n".join(body) + "\n", intro, ""))
        prose = []
    if found:
        found[-1].after = " ".join(p.strip() for p in prose if p.strip())
    for first, second in zip(found, found[1:]):
        if first.lang == "python" and second.lang == "text" and first.after.startswith("It prints"):
            first.output = second.text
    return found


def all_blocks(lang=None):
    return [b for page in PAGES for b in blocks(page) if lang is None or b.lang == lang]


def shown_file(block):
    """(path, whole) when the block shows a file: intro "... `path`:" (whole file) or "From `path`:" (an excerpt)."""
    match = re.search(r"`([^`\s]+)`:$", block.intro)
    if not match:
        return None
    return match.group(1), not re.search(r"\b[Ff]rom `[^`]+`:$", block.intro)


def commands(block):
    """The commands of a ```sh block: continuation lines joined, comments and blank lines left out."""
    out, pending = [], ""
    for line in block.text.splitlines():
        line = pending + line
        pending = ""
        if line.rstrip().endswith("\\"):
            pending = line.rstrip()[:-1] + " "
            continue
        line = re.sub(r"\s+#.*$", "", line).strip()
        if line and not line.startswith("#"):
            out.append(line)
    return out


# --------------------------------------------------------------------------
# The examples


def test_offline_example_prints_the_documented_cost():
    assert EXPECTED_OFFLINE_COST == 136
    result = run([PY, "examples/get_cost_offline.py"])
    assert result.stdout == OFFLINE_LINE + "\n"


def test_offline_example_needs_no_ros():
    probe = ("import runpy, sys; runpy.run_path('examples/get_cost_offline.py', run_name='__main__'); "
             "ros = sorted(m for m in sys.modules if m.split('.')[0] in ('rospy', 'tf2_ros', 'tf2_py', 'genpy', "
             "'rosbag') or m.split('.')[0].endswith('_msgs')); print(ros)")
    result = run([PY, "-c", probe])
    assert result.stdout.splitlines() == [OFFLINE_LINE, "[]"]


def test_documented_outputs_of_the_examples():
    api = read("doc/python_api.md")
    assert "It prints `%s`." % OFFLINE_LINE in api
    # the online example prints the same line; test/integration/docs_online_example.test checks it live
    assert "print `%s`" % OFFLINE_LINE in api
    online = read("test/integration/docs_online_example_test_node.py")
    assert '"cost at (2.45, 1.05), cell (24, 10): %d" % EXPECTED_COST' in online


# --------------------------------------------------------------------------
# Code blocks


def test_blocks_that_show_a_file_are_that_file():
    checked = 0
    for block in all_blocks():
        shown = shown_file(block)
        if shown is None:
            continue
        path, whole = shown
        content = read(path)
        if whole:
            assert block.text == content, "%r differs from %s" % (block, path)
        else:
            assert block.text in content, "%r is not an excerpt of %s" % (block, path)
        checked += 1
    # marker_layer.py, plugins.xml, package.xml (excerpt), setup.py, CMakeLists.txt, the examples
    assert checked >= 9


def test_python_blocks_run_and_print_what_the_page_shows():
    ran = 0
    for block in all_blocks("python"):
        if shown_file(block) is not None:
            continue
        assert "import rospy" not in block.text, "%r needs ROS: make it a file that a rostest runs" % block
        result = run([PY, "-c", block.text])
        if block.output is not None:
            assert result.stdout == block.output, "%r printed:\n%s" % (block, result.stdout)
        ran += 1
    assert ran >= 5


def test_online_python_blocks_are_files_run_by_a_rostest():
    for block in all_blocks("python"):
        if "import rospy" not in block.text:
            continue
        path, whole = shown_file(block)
        assert whole
        runners = [t for t in glob.glob(os.path.join(REPO, "test", "integration", "*_test_node.py"))
                   if path in open(t).read()]
        assert runners, "no rostest runs %s" % path


# --------------------------------------------------------------------------
# Commands

RUN_HERE = "run by this test"


def make_target(command):
    target = command.split()[1] if len(command.split()) > 1 else "test"
    assert re.search(r"^%s:" % re.escape(target), read("Makefile"), re.M), "no make target %s" % target
    return "the Makefile"


def in_file(path, needle):
    def check(command):
        assert needle in read(path), "%s does not run %r" % (path, command)
        return path
    return check


# command prefix -> what runs it (the first prefix that matches wins)
COVERAGE = [
    ("make ", make_target),
    ("source build/ws/devel/setup.bash", in_file("Makefile", "source $(DEVEL_SETUP)")),
    ("rospack find costmap_2d_py", RUN_HERE),
    ("rosmsg show costmap_2d_py/VoxelGrid", RUN_HERE),
    ("rosrun costmap_2d_py node", in_file("test/integration/static_map.test", 'pkg="costmap_2d_py" type="node"')),
    ("roslaunch costmap_2d_py example.launch use_sim_time:=false",
     in_file("test/integration/docs_example_launch.test", "launch/example.launch")),
    ("roslaunch costmap_2d_py move_base_costmaps.launch",
     in_file("test/integration/move_base_legacy.test", "launch/move_base_costmaps.launch")),
    ("rosrun costmap_2d_py replay ", RUN_HERE),
    ("rosrun costmap_2d_py render --topic ",
     in_file("test/integration/docs_example_layer_test_node.py", '"render", "--topic"')),
    ("rosrun costmap_2d_py render ", RUN_HERE),
    ("rosparam load examples/get_cost_online.yaml /get_cost_online",
     in_file("test/integration/docs_online_example_test_node.py",
             '"rosparam", "load", "examples/get_cost_online.yaml", "/get_cost_online"')),
    ("/usr/bin/python3 examples/get_cost_online.py",
     in_file("test/integration/docs_online_example_test_node.py", '"/usr/bin/python3", "examples/get_cost_online.py"')),
    ("/usr/bin/python3 examples/get_cost_offline.py", RUN_HERE),
    ("/usr/bin/python3 examples/grid_planner.py",
     in_file("test/unit/test_grid_planner.py", '["/usr/bin/python3", "examples/grid_planner.py"]')),
    ("rosparam load config/demo/navigate.yaml /navigate",
     in_file("test/integration/demo_drive_test_node.py", '"rosparam", "load", "config/demo/navigate.yaml", "/navigate"')),
    ("/usr/bin/python3 examples/navigate.py",
     in_file("test/integration/demo_drive_test_node.py", '"/usr/bin/python3", "examples/navigate.py"')),
]


def overlay_block():
    found = [b for b in blocks("doc/writing_a_layer.md") if b.lang == "sh" and "LAYER_WS=" in b.text]
    assert len(found) == 1
    return found[0]


def test_every_documented_command_is_run_by_a_test_or_make():
    overlay = overlay_block()
    seen = 0
    for block in all_blocks("sh"):
        if block.text == overlay.text:
            continue  # run whole by test_layer_package_builds_in_an_overlay_workspace
        for command in commands(block):
            runner = next((how for prefix, how in COVERAGE if command.startswith(prefix)), None)
            assert runner is not None, "%s: nothing runs %r" % (block.page, command)
            if runner is not RUN_HERE:
                runner(command)
            seen += 1
    assert seen >= 15


def rosrun_as_script(command):
    """`rosrun costmap_2d_py x ...` as the script rosrun finds, for a tree with no devel space."""
    return re.sub(r"^rosrun costmap_2d_py (\S+)", r"%s scripts/\1" % PY, command)


def in_devel(command):
    return "source %s >/dev/null && %s" % (DEVEL_SETUP, command)


def test_offline_tools_commands_write_what_the_page_says():
    shutil.rmtree(DOC_OUT, ignore_errors=True)
    have_devel = os.path.exists(DEVEL_SETUP)
    outputs = {}
    for block in blocks("doc/offline_tools.md"):
        if block.lang != "sh":
            continue
        for command in commands(block):
            if not re.match(r"rosrun costmap_2d_py (replay|render) (?!--topic)", command):
                continue
            shell = in_devel(command) if have_devel else rosrun_as_script(command)
            outputs[command] = run(shell, shell=True).stdout.strip().splitlines()[-1]
    replays = [c for c in outputs if " replay " in c]
    renders = [c for c in outputs if " render " in c]
    assert len(replays) == 2 and len(renders) == 4
    stated = re.findall(r"prints `(replayed [^`]+)`", read("doc/offline_tools.md"))
    assert stated == [outputs[replays[0]]] == ["replayed 22 ticks; grid 400x400 at 0.050 m in map -> build/docs/static_only"]
    for case in ("static_only", "local_laser"):
        out = os.path.join(DOC_OUT, case)
        grid = np.load(os.path.join(out, "costmap.npy"))
        golden = np.load(os.path.join(REPO, "test", "data", "conformance", case, "golden_costmap.npy"))
        assert grid.dtype == np.int8 and grid.shape == golden.shape
        assert np.array_equal(grid, golden)
        with open(os.path.join(out, "info.json")) as handle:
            info = json.load(handle)
        assert set(info) == {"resolution", "origin", "origin_orientation", "width", "height", "frame", "stamp",
                             "stamp_ns"}
        assert (info["height"], info["width"]) == grid.shape
        # the map_server copy loads back to the same values
        from costmap_2d_py.map_io import load_map

        assert np.array_equal(load_map(os.path.join(out, "costmap.yaml")).data, grid)
    for command in renders:
        png = command.split("--out ")[1].split()[0]
        assert outputs[command].startswith("wrote %s (" % png) and outputs[command].endswith(" cells)")
        with open(os.path.join(REPO, png), "rb") as handle:
            assert handle.read(8) == b"\x89PNG\r\n\x1a\n"


def test_rospack_and_rosmsg_commands():
    if not os.path.exists(DEVEL_SETUP):
        pytest.skip("no devel space (make build)")
    found = run(in_devel("rospack find costmap_2d_py"), shell=True).stdout.strip()
    assert os.path.realpath(os.path.join(found, "package.xml")) == os.path.join(REPO, "package.xml")
    shown = run(in_devel("rosmsg show costmap_2d_py/VoxelGrid"), shell=True).stdout
    assert [line.split()[-1] for line in shown.splitlines() if line and not line.startswith(" ")] == [
        "header", "data", "origin", "resolutions", "size_x", "size_y", "size_z"]


def test_layer_package_builds_in_an_overlay_workspace(tmp_path):
    if not os.path.exists(DEVEL_SETUP):
        pytest.skip("no devel space (make build)")
    if shutil.which("catkin_make") is None:
        pytest.skip("catkin_make not installed")
    block = overlay_block()
    workspace = str(tmp_path / "layer_ws")
    assert "LAYER_WS=/tmp/layer_ws\n" in block.text
    script = "set -e\n" + block.text.replace("LAYER_WS=/tmp/layer_ws\n", "LAYER_WS=%s\n" % workspace)
    # then, in the overlay's environment, the layer loads by its type name
    script += ("%s -c \"from costmap_2d_py.ros.plugin_loader import ClassLoader; "
               "print(type(ClassLoader().create_instance('example_layer_pkg::MarkerLayer')))\"\n" % PY)
    env = env_with_src()
    env.pop("PYTHONPATH")  # the overlay's setup.bash must provide everything
    result = subprocess.run(["/bin/bash", "-c", script], cwd=REPO, env=env, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    lines = result.stdout.splitlines()
    assert "example_layer_pkg %s/src/example_layer_pkg/plugins.xml" % workspace in lines
    assert lines[-1] == "<class 'example_layer_pkg.marker_layer.MarkerLayer'>"


# --------------------------------------------------------------------------
# Names, parameters, paths


def test_rosrun_names_existing_scripts():
    names = set()
    for page in PAGES:
        names.update(re.findall(r"rosrun costmap_2d_py ([\w.-]+)", read(page)))
    assert {"node", "replay", "render"} <= names
    for name in names:
        path = os.path.join(REPO, "scripts", name)
        assert os.path.isfile(path) and os.access(path, os.X_OK), "scripts/%s" % name


def parameter_rows():
    """(section, name, type, default, range) of every row of doc/parameters.md's parameter tables."""
    rows, section, header = [], "", None
    for line in read("doc/parameters.md").splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
            continue
        if header[:4] != ["name", "type", "default", "range"] or set(cells[0]) <= set("- "):
            continue
        match = re.fullmatch(r"`([\w]+)`", cells[0])
        assert match, "a parameter name cell must be one `name`: %r" % cells[0]
        rows.append((section, match.group(1), cells[1], cells[2], cells[3]))
    return rows


def code_text():
    paths = glob.glob(os.path.join(SRC, "**", "*.py"), recursive=True) + glob.glob(os.path.join(REPO, "cfg", "*.cfg"))
    return "\n".join(open(p).read() for p in paths)


def test_every_documented_parameter_is_read_by_the_code():
    rows = parameter_rows()
    assert len(rows) >= 60
    code = code_text()
    for section, name, _, _, _ in rows:
        assert '"%s"' % name in code, "%s: parameter %s is not in src/" % (section, name)


def documented_value(text):
    text = text.strip("`")
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def reconfigure_fields():
    """section -> {name: (default, min, max)} from the code's own cfg tables."""
    from costmap_2d_py.host import InMemoryHost
    from costmap_2d_py.layers import inflation_layer, voxel_layer
    from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
    from costmap_2d_py.ros.reconfigure import COSTMAP_2D_FIELDS

    obstacle = ObstacleLayer()
    obstacle.host = InMemoryHost("/costmap_node/costmap/obstacle_layer")
    obstacle_defaults = obstacle.read_reconfigure_params()
    return {
        "The costmap (Costmap2DROS)": {n: (d, lo, hi) for n, _, d, lo, hi in COSTMAP_2D_FIELDS},
        "Static layer": {"enabled": (True, None, None)},
        "Obstacle layer": {n: (d, None, None) for n, d in obstacle_defaults.items()},
        "Voxel layer": {n: (d, lo, hi) for n, (_, d, lo, hi) in voxel_layer.CONFIG_FIELDS.items()},
        "Inflation layer": dict(inflation_layer._CONFIG),
    }


def test_documented_reconfigure_defaults_and_ranges_are_the_codes():
    fields = reconfigure_fields()
    checked = 0
    for section, name, _, default, value_range in parameter_rows():
        spec = fields.get(section, {}).get(name)
        if spec is None or (section == "Obstacle layer" and name == "max_obstacle_height" and "0 .. 50" not in value_range):
            continue  # not a cfg field (the per-source max_obstacle_height is not)
        code_default, low, high = spec
        assert documented_value(default) == code_default, "%s %s: default %s, code %r" % (section, name, default,
                                                                                        code_default)
        bounds = re.fullmatch(r"(-?[\d.]+) \.\.( -?[\d.]+)?(?: .*)?", value_range)
        if bounds and low is not None:
            assert float(bounds.group(1)) == low, "%s %s: min" % (section, name)
            if bounds.group(2):
                assert float(bounds.group(2)) == high, "%s %s: max" % (section, name)
        checked += 1
    assert checked == 11 + 1 + 4 + 9 + 4


def test_documented_static_layer_defaults_are_the_codes():
    from costmap_2d_py.host import InMemoryHost
    from costmap_2d_py.layered_costmap import LayeredCostmap
    from costmap_2d_py.layers.static_layer import StaticLayer

    node = InMemoryHost("/")
    layered = LayeredCostmap("map", False, True)
    layer = StaticLayer()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/static_layer", node.child("/costmap_node/costmap/static_layer"), node)
    actual = {"map_topic": "map" if layer.map_topic == "/map" else layer.map_topic,
              "first_map_only": layer.first_map_only, "subscribe_to_updates": layer.subscribe_to_updates,
              "track_unknown_space": layer.track_unknown_space, "use_maximum": layer.use_maximum,
              "lethal_cost_threshold": layer.lethal_threshold,
              "unknown_cost_value": -1 if layer.unknown_cost_value == 255 else layer.unknown_cost_value,
              "trinary_costmap": layer.trinary_costmap, "enabled": layer.enabled,
              "max_map_cells": layer.max_map_cells}
    documented = {name: documented_value(default) for section, name, _, default, _ in parameter_rows()
                  if section == "Static layer"}
    assert documented == actual


# the modules that read each section's parameters
SECTION_MODULES = {
    "The node": ["ros/node.py"],
    "The costmap (Costmap2DROS)": ["ros/costmap_2d_ros.py", "footprint.py"],
    "Static layer": ["layers/static_layer.py"],
    "Obstacle layer": ["layers/obstacle_layer.py"],
    "Voxel layer": ["layers/voxel_layer.py"],
    "Inflation layer": ["layers/inflation_layer.py"],
}


def test_documented_literal_defaults_match_the_param_calls():
    """For parameters read as host.param("name", default) or _param_x(host, "name", default) in the
    section's module, the documented default is that literal."""
    literal = {"true": "True", "false": "False"}
    checked = 0
    for section, name, _, default, _ in parameter_rows():
        code = "\n".join(read(os.path.join("src", "costmap_2d_py", m)) for m in SECTION_MODULES[section])
        reads = re.findall(r'\(\s*\w+,\s*"%s",\s*([^()]+?)\)' % name, code)
        reads += re.findall(r'\.param\(\s*"%s",\s*([^()]+?)\)' % name, code)
        literals = [r.strip() for r in reads if re.fullmatch(r'-?[\d.]+|True|False|"[^"]*"', r.strip())]
        if not literals:
            continue
        want = default.strip("`")
        want = literal.get(want, want)
        numeric = re.fullmatch(r"-?[\d.]+", want) is not None
        assert any((float(lit) == float(want)) if numeric and re.fullmatch(r"-?[\d.]+", lit) else lit.strip('"') == want.strip('"')
                   for lit in literals), "%s %s: documented %s, code reads %s" % (section, name, default, literals)
        checked += 1
    assert checked >= 20


PATH_PREFIXES = ("src/", "scripts/", "launch/", "config/", "cfg/", "doc/", "examples/", "test/", "maps/", "bench/",
                 "msg/")
TOP_FILES = ("Makefile", "README.md", "package.xml", "plugins.xml", "CMakeLists.txt", "setup.py")


def mentioned_paths(page):
    text = read(page)
    for token in re.findall(r"`([^`\s]+)`", text):
        token = token.rstrip(".,:;")
        if token in TOP_FILES or token.startswith(PATH_PREFIXES):
            if "<" not in token and "$" not in token:
                yield token, os.path.join(REPO, token)
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if not re.match(r"^(https?:|#|mailto:)", target):
            yield target, os.path.join(REPO, os.path.dirname(page), target.split("#")[0])


def test_every_mentioned_path_exists():
    checked = 0
    for page in PAGES:
        for token, path in mentioned_paths(page):
            assert glob.glob(path), "%s names %s, which does not exist" % (page, token)
            checked += 1
    assert checked >= 80


# --------------------------------------------------------------------------
# The migration page's recipe


def occupancy_to_static_cost(occupancy):
    """What the recipe's static layer makes of a published value (trinary off, lethal at 99, -1 unknown)."""
    value = int(occupancy) & 0xFF
    if value == 255:
        return 255
    if value >= 99:
        return 254
    return int(value / 99.0 * 254)


def published_value(cost):
    """costmap_2d's cost -> OccupancyGrid value."""
    return {0: 0, 253: 99, 254: 100, 255: -1}.get(cost, 1 + (97 * (cost - 1)) // 251)


def wall_map(cells):
    height, width = cells.shape
    return Msg(header=Msg(frame_id="map", stamp=0.0), data=cells.ravel().copy(),
               info=Msg(width=width, height=height, resolution=0.1,
                        origin=Msg(position=Msg(x=0.0, y=0.0, z=0.0), orientation=Msg(x=0.0, y=0.0, z=0.0, w=1.0))))


def test_move_base_costmap_fed_through_a_static_layer():
    from costmap_2d_py.host import InMemoryHost, StaticTransforms
    from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS

    recipe = "examples/move_base_global_costmap_params.yaml"
    assert recipe in read("doc/migration.md")
    move_base = yaml.safe_load(read(recipe))
    ours = {"global_frame": "map", "robot_base_frame": "base_link", "publish_frequency": 10.0,
            "robot_radius": 0.2, "footprint_padding": 0.0, "track_unknown_space": True,
            "plugins": [{"name": "static_layer", "type": "costmap_2d::StaticLayer"},
                        {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}],
            "inflation_layer": {"inflation_radius": 0.6, "cost_scaling_factor": 3.0}}
    transforms = StaticTransforms()
    transforms.set("map", "base_link", (0.5, 0.5, 0.0))
    root = InMemoryHost("/", params={"costmap_node": {"global_costmap": ours}, "move_base": move_base},
                        transforms=transforms)
    cells = np.zeros((20, 40), dtype=np.int8)
    cells[:, 20] = 100
    cells[15:, 30:] = -1
    root.publish("/map", wall_map(cells), latch=True)
    node_side = Costmap2DROS("global_costmap", root.child("/costmap_node"))
    move_base_side = Costmap2DROS("global_costmap", root.child("/move_base"))
    clock = [10.0]

    def cycle():
        clock[0] += 0.2
        root.set_time(clock[0])
        assert node_side.update_map()
        published = node_side.publish_step()
        assert move_base_side.update_map()
        return published

    def check_every_cell():
        source = node_side.get_costmap().costmap
        target = move_base_side.get_costmap().costmap
        assert target.shape == source.shape == (20, 40)
        expected = np.vectorize(lambda c: occupancy_to_static_cost(published_value(int(c))))(source)
        np.testing.assert_array_equal(target, expected)
        pairs = set(zip(source.ravel().tolist(), target.ravel().tolist()))
        # the page's claims: free, unknown, lethal kept; inscribed -> lethal; c in 1..252 -> [c - 3, c + 1]
        assert {(0, 0), (253, 254), (254, 254), (255, 255)} <= pairs
        for cost, back in pairs:
            if 1 <= cost <= 252:
                assert cost - 3 <= back <= cost + 1
        return pairs

    assert cycle() and cycle()
    pairs = check_every_cell()
    assert len([p for p in pairs if 1 <= p[0] <= 252]) >= 4  # inflated costs were compared
    full = root.publication("/costmap_node/global_costmap/costmap")
    updates = root.publication("/costmap_node/global_costmap/costmap_updates")
    assert len(full.messages) == 1
    # a change of the node's grid reaches move_base's costmap as an update
    cells[5, 5] = 100
    root.publish("/map", wall_map(cells), latch=True)
    n_updates = len(updates.messages)
    cycle()
    cycle()
    assert len(full.messages) == 1 and len(updates.messages) > n_updates
    assert move_base_side.get_costmap().get_cost(5, 5) == 254
    check_every_cell()
    # the whole round trip on the published scale is monotonic, 1..252 -> 2..251
    backs = [occupancy_to_static_cost(published_value(c)) for c in range(1, 253)]
    assert backs == sorted(backs) and (backs[0], backs[-1]) == (2, 251)
    assert all(c - 3 <= b <= c + 1 for c, b in zip(range(1, 253), backs))
