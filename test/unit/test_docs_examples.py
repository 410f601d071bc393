"""Tests of the documentation (README.md, doc/*.md) and examples/: what the pages say runs, and says the truth.

* examples/get_cost_offline.py prints the cost the docs give (136, computed
  here from the inflation formula);
* every code block that shows a file is that file, and every other Python
  block on the pages runs (offline, in a subprocess) and prints the output
  shown under it; a block that needs rospy must be a copy of a file that a
  rostest runs;
* every command in a ```sh block is mapped to what runs it, and checked to be
  run there as written: a test here (the offline replay and render commands,
  rospack / rosmsg, the overlay workspace of writing_a_layer.md), a rostest
  (its launch file's <node> or <include> and <arg>s, or its test node's
  argv), or a make target;
* every `rosrun costmap_2d_py <x>` is a script in scripts/; every parameter
  in doc/parameters.md is asked for by the code that owns it (recorded on an
  in-memory host) with the documented default (and the defaults and ranges
  of the dynamic_reconfigure fields are the code's); every path and link
  exists;
* the migration page's recipe (move_base's costmap fed from this node's
  topics through a static layer) gives back the costs it says.

No rospy here: ROS tools run in subprocesses.
"""

import ast
import glob
import inspect
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import xml.etree.ElementTree as ElementTree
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
# Commands: each documented command, and the test that runs it as written


def command_words(command):
    """A documented command's words, $PWD being the repository (the pages run from there)."""
    return [w.replace("$PWD", REPO) for w in shlex.split(command)]


def argv_lists(path, function=None):
    """Every list literal in a Python file (or in one of its functions) as the strings it holds, a name
    standing for a module-level string constant read as that string and anything else as None."""
    tree = ast.parse(read(path))
    constants = {node.targets[0].id: node.value.value for node in tree.body
                 if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)
                 and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)}
    if function is not None:
        tree = next(node for node in ast.walk(tree) if isinstance(node, ast.FunctionDef) and node.name == function)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.List):
            found.append([e.value if isinstance(e, ast.Constant) and isinstance(e.value, str)
                          else constants.get(e.id) if isinstance(e, ast.Name) else None for e in node.elts])
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            found.append(node.value)
    return found


def runs_as_documented(argv, words):
    """argv runs the documented words: the same words in order, but the file an --out names (the test's own)
    and options the test adds after them (a longer --timeout)."""
    if len(argv) < len(words):
        return False
    for k, word in enumerate(words):
        if argv[k] != word and not (k > 0 and words[k - 1] == "--out"):
            return False
    return True


def here(function):
    """Run by `function` of this file, which holds the command as written (a string, or an argv list)."""
    def check(page, command):
        assert callable(globals().get(function)), "no test %s here" % function
        words = command_words(command)
        assert any(item == command if isinstance(item, str) else runs_as_documented(item, words)
                   for item in argv_lists("test/unit/test_docs_examples.py", function)), \
            "%s does not run %r" % (function, command)
        return "test/unit/test_docs_examples.py::" + function
    return check


def page_commands_run_here(function, pattern):
    """Run by `function` of this file, which runs every command of doc/offline_tools.md that `pattern` matches."""
    def check(page, command):
        assert page == "doc/offline_tools.md" and re.match(pattern, command), (page, command)
        assert "OFFLINE_TOOL_COMMAND" in inspect.getsource(globals()[function])
        return "test/unit/test_docs_examples.py::" + function
    return check


def rostest_file_running(node_file):
    """The .test files of test/integration whose <test> runs `node_file`."""
    name = os.path.basename(node_file)
    return [path for path in sorted(glob.glob(os.path.join(REPO, "test", "integration", "*.test")))
            if any(t.get("type") == name for t in ElementTree.parse(path).getroot().iter("test"))]


def run_by_test_node(node_file):
    """Run by the rostest node `node_file` (a subprocess of an argv list as documented), which a .test runs."""
    def check(page, command):
        words = command_words(command)
        assert any(isinstance(item, list) and runs_as_documented(item, words) for item in argv_lists(node_file)), \
            "%s does not run %r" % (node_file, command)
        assert rostest_file_running(node_file), "no .test runs %s" % node_file
        return node_file
    return check


def run_by_unit_test(test_file, function):
    """Run by `function` of the unit test file `test_file`, which holds the command as an argv list."""
    def check(page, command):
        words = command_words(command)
        assert any(isinstance(item, list) and runs_as_documented(item, words)
                   for item in argv_lists(test_file, function)), "%s::%s does not run %r" % (test_file, function, command)
        return "%s::%s" % (test_file, function)
    return check


def launched_by(test_file):
    """Run by the rostest `test_file`: `rosrun PKG TYPE ARGS` as one of its <node pkg type args>, `roslaunch
    PKG FILE NAME:=VALUE...` as an <include> of that launch file with exactly those <arg>s."""
    def check(page, command):
        root = ElementTree.parse(os.path.join(REPO, test_file)).getroot()
        words = command_words(command)
        if words[0] == "rosrun":
            pkg, type_, args = words[1], words[2], words[3:]
            assert any(n.get("pkg") == pkg and n.get("type") == type_ and (n.get("args") or "").split() == args
                       for n in root.iter("node")), "%s has no <node> for %r" % (test_file, command)
        else:
            assert words[0] == "roslaunch"
            pkg, launch = words[1], words[2]
            args = dict(w.split(":=", 1) for w in words[3:])
            includes = [i for i in root.iter("include") if i.get("file") == "$(find %s)/launch/%s" % (pkg, launch)]
            given = [{a.get("name"): a.get("value").replace("$(find %s)" % pkg, REPO) for a in i.iter("arg")}
                     for i in includes]
            assert args in given, "%s includes %s with %s, not %s" % (test_file, launch, given, args)
        return test_file
    return check


def make_target(page, command):
    target = command.split()[1] if len(command.split()) > 1 else "test"
    assert re.search(r"^%s:" % re.escape(target), read("Makefile"), re.M), "no make target %s" % target
    return "the Makefile"


def sourced_by_the_makefile(page, command):
    assert "source $(DEVEL_SETUP)" in read("Makefile") and "DEVEL_SETUP := $(WS)/devel/setup.bash" in read("Makefile")
    return "the Makefile"


# what runs each documented command (the first prefix that matches wins)
OFFLINE_TOOL_COMMAND = r"rosrun costmap_2d_py (replay|render|fleet_bags) (?!--topic)"
COVERAGE = [
    ("make ", make_target),
    ("source build/ws/devel/setup.bash", sourced_by_the_makefile),
    ("rospack find costmap_2d_py", here("test_rospack_and_rosmsg_commands")),
    ("rosmsg show costmap_2d_py/VoxelGrid", here("test_rospack_and_rosmsg_commands")),
    ("rosrun costmap_2d_py node __name:=move_base ",
     run_by_test_node("test/integration/move_base_layout_test_node.py")),
    ("rosrun costmap_2d_py node", launched_by("test/integration/static_map.test")),
    ("roslaunch costmap_2d_py move_base.launch", launched_by("test/integration/move_base_layout.test")),
    ("rosservice call /costmap_node/", run_by_test_node("test/integration/services_test_node.py")),
    ("roslaunch costmap_2d_py example.launch ", launched_by("test/integration/docs_example_launch.test")),
    ("roslaunch costmap_2d_py move_base_costmaps.launch ", launched_by("test/integration/docs_move_base_launch.test")),
    ("rosrun costmap_2d_py render --topic ", run_by_test_node("test/integration/docs_example_layer_test_node.py")),
    ("rosrun costmap_2d_py replay ", page_commands_run_here("test_offline_tools_commands_write_what_the_page_says",
                                                            OFFLINE_TOOL_COMMAND)),
    ("rosrun costmap_2d_py render ", page_commands_run_here("test_offline_tools_commands_write_what_the_page_says",
                                                            OFFLINE_TOOL_COMMAND)),
    ("rosrun costmap_2d_py fleet_bags ", page_commands_run_here("test_offline_tools_commands_write_what_the_page_says",
                                                                OFFLINE_TOOL_COMMAND)),
    ("/usr/bin/python3 examples/get_cost_offline.py", here("test_offline_example_prints_the_documented_cost")),
    ("/usr/bin/python3 examples/grid_planner.py", run_by_unit_test("test/unit/test_grid_planner.py",
                                                                    "test_offline_run_plans_every_demo_goal")),
    ("rosparam load config/demo/navigate.yaml /navigate",
     run_by_test_node("test/integration/demo_drive_test_node.py")),
    ("/usr/bin/python3 examples/navigate.py", run_by_test_node("test/integration/demo_drive_test_node.py")),
]


def overlay_block():
    found = [b for b in blocks("doc/writing_a_layer.md") if b.lang == "sh" and "LAYER_WS=" in b.text]
    assert len(found) == 1
    return found[0]


def test_every_documented_command_is_run_by_a_test_or_make():
    """Each command of a ```sh block is run, as written, by the test (or make target) mapped to it: that
    test's launch file, argv list or string is checked to be that command."""
    overlay = overlay_block()
    runners = set()
    for block in all_blocks("sh"):
        if block.text == overlay.text:
            continue  # run whole by test_layer_package_builds_in_an_overlay_workspace
        for command in commands(block):
            check = next((how for prefix, how in COVERAGE if command.startswith(prefix)), None)
            assert check is not None, "%s: nothing runs %r" % (block.page, command)
            runners.add(check(block.page, command))
    assert len(runners) >= 8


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
            if not re.match(OFFLINE_TOOL_COMMAND, command):
                continue
            shell = in_devel(command) if have_devel else rosrun_as_script(command)
            outputs[command] = run(shell, shell=True).stdout.strip().splitlines()[-1]
    replays = [c for c in outputs if " replay " in c and "--workers" not in c]
    renders = [c for c in outputs if " render " in c]
    fleet = [c for c in outputs if " fleet_bags " in c or "--workers" in c]
    assert len(replays) == 2 and len(renders) == 4 and len(fleet) == 3
    check_fleet_commands(fleet, outputs)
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


def check_fleet_commands(commands, outputs):
    """The fleet section: the bags, the summary of a glob of them, the
    comparison; each prints the line the page says and writes its tables."""
    page = read("doc/offline_tools.md")
    stated = re.findall(r"prints `((?:wrote|replayed|compared) [^`]+ -> build/docs/fleet[^`]*|wrote \d+ bags[^`]+)`",
                        page) + re.findall(r"second `(replayed [^`]+)`", page)
    assert sorted(outputs[c] for c in commands) == sorted(stated)
    bags = sorted(glob.glob(os.path.join(DOC_OUT, "fleet_bags", "*.bag")))
    assert [os.path.basename(b) for b in bags] == ["drive_0.bag", "drive_1.bag", "drive_2.bag"]
    with open(os.path.join(DOC_OUT, "fleet", "summary.md")) as handle:
        lines = handle.read().splitlines()
    assert len(lines) == 2 + 3 and all("| ok |" in line for line in lines[2:])
    for name in ("drive_0", "drive_1", "drive_2"):
        grid = np.load(os.path.join(DOC_OUT, "fleet", name, "costmap.npy"))
        assert grid.shape == (160, 160) and grid.dtype == np.int8
        for folder in ("a", "b"):
            assert os.path.exists(os.path.join(DOC_OUT, "fleet_compare", name, folder, "costmap.npy"))
        # configuration A of the comparison is the summary run's grid
        assert np.array_equal(np.load(os.path.join(DOC_OUT, "fleet_compare", name, "a", "costmap.npy")), grid)
        with open(os.path.join(DOC_OUT, "fleet_compare", name, "difference.png"), "rb") as handle:
            assert handle.read(8) == b"\x89PNG\r\n\x1a\n"
    with open(os.path.join(DOC_OUT, "fleet_compare", "compare.md")) as handle:
        assert len(handle.read().splitlines()) == 2 + 3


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


def parameter_rows(with_table=False):
    """(section, name, type, default, range) of every row of doc/parameters.md's parameter tables (with
    with_table, the table's index within its section as well: the obstacle layer's per-source table is 1)."""
    rows, section, header, table = [], "", None, -1
    for line in read("doc/parameters.md").splitlines():
        if line.startswith("## "):
            section, table = line[3:].strip(), -1
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
            if header[:4] == ["name", "type", "default", "range"]:
                table += 1
            continue
        if header[:4] != ["name", "type", "default", "range"] or set(cells[0]) <= set("- "):
            continue
        match = re.fullmatch(r"`([\w]+)`", cells[0])
        assert match, "a parameter name cell must be one `name`: %r" % cells[0]
        row = (section, match.group(1), cells[1], cells[2], cells[3])
        rows.append(row + (table,) if with_table else row)
    return rows


_UNSET = object()


def recording_host(namespace, params):
    """An InMemoryHost whose parameter store records every name asked for: reads (with the default the code
    passes), has_param checks and searchParam keys. Returns (host, reads): reads[full name] = [defaults]
    (_UNSET for a read with none), reads[("search", namespace, key)] = True."""
    from costmap_2d_py.host import InMemoryHost, ParamStore

    reads = {}

    class RecordingStore(ParamStore):
        def get(self, name, default=_UNSET):
            # a bare object() is a caller's "no default" sentinel (the host's own)
            reads.setdefault(name, []).append(_UNSET if type(default) is object else default)
            return super().get(name) if default is _UNSET else super().get(name, default)

        def has(self, name):
            reads.setdefault(name, [])
            return super().has(name)

        def search(self, search_namespace, key):
            reads[("search", search_namespace.rstrip("/"), key)] = True
            return super().search(search_namespace, key)

    host = InMemoryHost(namespace, params=RecordingStore(params))
    host.transforms.set("map", "base_link", (0.0, 0.0, 0.0))
    return host, reads


def asked(reads, namespace, name):
    """(whether `name` was read, checked or searched for from `namespace`, the defaults it was read with)."""
    full = namespace.rstrip("/") + "/" + name
    searched = any(key[0] == "search" and key[1] == namespace.rstrip("/") and key[2] == name
                   for key in reads if isinstance(key, tuple))
    return full in reads or searched, [d for d in reads.get(full, []) if d is not _UNSET and d is not None]


def documented_parameters_as_read():
    """Run what reads each section's parameters on recording hosts, with nothing set but what it needs to
    start: {section: {table index: (the table's namespace, reads, context)}}; context maps a documented
    default that is not a literal, and a parameter searched for and found nowhere, to the code's value."""
    from costmap_2d_py.filters.speed_filter import SpeedFilter
    from costmap_2d_py.layered_costmap import LayeredCostmap
    from costmap_2d_py.layers.denoise_layer import DenoiseLayer
    from costmap_2d_py.layers.inflation_layer import InflationLayer
    from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
    from costmap_2d_py.layers.range_sensor_layer import RangeSensorLayer
    from costmap_2d_py.layers.static_layer import StaticLayer
    from costmap_2d_py.layers.voxel_layer import VoxelLayer
    from costmap_2d_py.ros import node
    from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS

    found = {}
    host, reads = recording_host("/costmap_node", {})
    assert node.costmap_names(host) == ["costmap"]
    found["The node"] = {0: ("/costmap_node", reads, {})}

    host, reads = recording_host("/costmap_node", {"costmap_node": {"costmap": {"plugins": []}}})
    costmap_ros = Costmap2DROS("costmap", host, wait_for_transform=False)
    costmap_ros.shutdown()
    found["The costmap (Costmap2DROS)"] = {0: ("/costmap_node/costmap", reads, {})}

    def layer_reads(cls, source=None, params=None):
        ns = "/costmap_node/costmap/layer"
        params = dict(params or {})
        if source:
            params.update({"observation_sources": source, source: {"data_type": "LaserScan"}})
        host, reads = recording_host("/", {"costmap_node": {"costmap": {"layer": params}}})
        layered = LayeredCostmap("map", False, False)
        layer = cls()
        layered.add_plugin(layer)
        layer.initialize(layered, "costmap/layer", host.child(ns), host)
        context = {"the costmap's `track_unknown_space`": layered.is_track_unknown(), "the source's name": source}
        return ns, reads, context, layer

    ns, reads, context, _ = layer_reads(StaticLayer)
    found["Static layer"] = {0: (ns, reads, context)}
    ns, reads, context, layer = layer_reads(ObstacleLayer, source="front_scan")
    buffer, = layer.observation_buffers
    source_context = dict(context, obstacle_range=buffer.obstacle_range, raytrace_range=buffer.raytrace_range,
                          obstacle_min_range=buffer.obstacle_min_range, raytrace_min_range=buffer.raytrace_min_range)
    found["Obstacle layer"] = {0: (ns, reads, context), 1: (ns + "/front_scan", reads, source_context)}
    ns, reads, context, _ = layer_reads(VoxelLayer)
    found["Voxel layer"] = {0: (ns, reads, context)}
    ns, reads, context, _ = layer_reads(InflationLayer)
    found["Inflation layer"] = {0: (ns, reads, context)}
    ns, reads, context, _ = layer_reads(RangeSensorLayer)
    found["Range sensor layer"] = {0: (ns, reads, dict(context, **{'`["/sonar"]`': ["/sonar"]}))}
    ns, reads, context, _ = layer_reads(DenoiseLayer)
    found["Denoise layer"] = {0: (ns, reads, context)}
    # the speed filter reads the common filter parameters and its own; the info topic must be set to start
    ns, reads, context, _ = layer_reads(SpeedFilter, params={"filter_info_topic": "/costmap_filter_info"})
    found["Costmap filters: keepout and speed"] = {0: (ns, reads, context)}
    return found


# published_footprint_topic is searched for; when it is found nowhere, published_footprint is read (costmap_2d's
# own fallback), with the default the page gives
READ_INSTEAD_WHEN_NOT_FOUND = {"published_footprint_topic": "published_footprint"}


def test_every_documented_parameter_is_read_by_the_code_with_its_default():
    """Each parameter of every table in doc/parameters.md is asked for by the code that owns it, run here on
    a host that records the names asked for (nothing set, so every default is the one the code goes on
    with), and its documented default is the default the code reads it with (for a parameter found with
    searchParam nowhere, the value the code then uses). No row is passed over."""
    found = documented_parameters_as_read()
    rows = parameter_rows(with_table=True)
    assert len(rows) >= 60
    for section, name, _, default, _, table in rows:
        assert section in found and table in found[section], "%s: nothing here reads table %d" % (section, table)
        ns, reads, context = found[section][table]
        was_asked, defaults = asked(reads, ns, name)
        assert was_asked, "%s: %s is documented in %s, but the code never asks for it" % (section, name, ns)
        if name in READ_INSTEAD_WHEN_NOT_FOUND:
            defaults = asked(reads, ns, READ_INSTEAD_WHEN_NOT_FOUND[name])[1]
        text = default.strip()
        if text == "none":
            assert defaults == [], "%s %s: documented with no default, read with %r" % (section, name, defaults)
            continue
        expected = context[text] if text in context else documented_value(text)
        if expected == '""':
            expected = ""
        if name == "costmaps":
            expected = yaml.safe_load(expected)
        if name in context:
            assert context[name] == expected, "%s %s: documented %s, the code uses %r" % (section, name, default,
                                                                                        context[name])
            continue
        assert any(d == expected and type(d) is type(expected) or (type(d), type(expected)) == (int, float) and
                   d == expected for d in defaults), \
            "%s %s: documented default %s, the code reads it with %r" % (section, name, default, defaults)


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
    from costmap_2d_py.layers import inflation_layer, range_sensor_layer, voxel_layer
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
        "Range sensor layer": {n: (d, lo, hi) for n, _, d, lo, hi in range_sensor_layer.CONFIG_FIELDS},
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
    assert checked == 11 + 1 + 4 + 9 + 4 + 7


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
              "max_map_cells": layer.max_map_cells, "footprint_clearing_enabled": layer.footprint_clearing_enabled}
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
    "Range sensor layer": ["layers/range_sensor_layer.py"],
    "Denoise layer": ["layers/denoise_layer.py"],
    "Costmap filters: keepout and speed": ["filters/costmap_filter.py", "filters/speed_filter.py"],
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
