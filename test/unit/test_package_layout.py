"""The package's layout (DESIGN.md): the library (the core, layers/, kernels/, the ROS shell ros/) never
imports the rig (sim/) or the tools (tools/); nothing outside ros/ imports ROS; kernels/ holds the library's
kernels only."""

import os
import re
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(REPO, "src")
PACKAGE = os.path.join(SRC, "costmap_2d_py")
NOT_LIBRARY = ("sim", "tools")
# the house rule's hook, exactly
ROS_IMPORT = re.compile(r"^\s*(import|from)\s+(rospy|tf2_ros|rosbag|sensor_msgs|nav_msgs|map_msgs|geometry_msgs)\b")


def modules(where=PACKAGE):
    """(dotted name, path) of every .py module under `where`."""
    found = []
    for root, dirs, files in os.walk(where):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(root, name)
                rel = os.path.relpath(path, SRC)[:-3].split(os.sep)
                if rel[-1] == "__init__":
                    rel = rel[:-1]
                found.append((".".join(rel), path))
    return found


def library_modules():
    return [(name, path) for name, path in modules()
            if name.split(".")[1:2] not in ([part] for part in NOT_LIBRARY)]


def test_the_layout_is_split_as_documented():
    names = {name for name, _ in modules()}
    assert {"costmap_2d_py.sim", "costmap_2d_py.tools", "costmap_2d_py.ros"} <= names
    for rig in ("world", "raycast", "demo_map", "robot", "map_publisher", "demo", "lockstep_player"):
        assert "costmap_2d_py.sim." + rig in names
    for tool in ("replay", "render", "markers"):
        assert "costmap_2d_py.tools." + tool in names
    # the library's kernels only: the simulator's ray casting lives in sim/
    kernels = sorted(n for n in names if n.startswith("costmap_2d_py.kernels."))
    assert "costmap_2d_py.kernels.sim" not in kernels and kernels


def test_library_import_lines_never_name_the_rig_or_the_tools():
    pattern = re.compile(r"^\s*(from|import)\s+(costmap_2d_py\.|\.+)(sim|tools)\b|"
                         r"^\s*from\s+(costmap_2d_py|\.+)\s+import\s+.*\b(sim|tools)\b")
    offending = []
    for name, path in library_modules():
        with open(path) as handle:
            for number, line in enumerate(handle, 1):
                if pattern.match(line):
                    offending.append("%s:%d: %s" % (os.path.relpath(path, REPO), number, line.strip()))
    assert offending == []


def test_importing_every_library_module_loads_no_rig_or_tool_module():
    names = [name for name, _ in library_modules()]
    code = "\n".join([
        "import importlib, sys",
        "sys.path.insert(0, %r)" % SRC,
        "for name in %r:" % names,
        "    importlib.import_module(name)",
        "bad = sorted(m for m in sys.modules if m.split('.')[:2] in (['costmap_2d_py', 'sim'], "
        "['costmap_2d_py', 'tools']))",
        "print(len(%r), bad)" % names,
        "sys.exit(1 if bad else 0)",
    ])
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.strip() == "%d []" % len(names)


def test_nothing_outside_ros_imports_ros():
    offending = []
    for name, path in modules():
        if name.split(".")[1:2] == ["ros"]:
            continue
        with open(path) as handle:
            for number, line in enumerate(handle, 1):
                if ROS_IMPORT.match(line):
                    offending.append("%s:%d: %s" % (os.path.relpath(path, REPO), number, line.strip()))
    assert offending == []


def test_every_name_the_rig_and_the_tools_import_exists():
    """The rig and the tools import their ROS side inside functions (so that their pure parts load without a
    master): each such name must exist, though no unit test runs the function."""
    import ast

    checks = []
    for name, path in modules():
        if name.split(".")[1:2] not in (["sim"], ["tools"]):
            continue
        package = name if path.endswith("__init__.py") else name.rsplit(".", 1)[0]
        with open(path) as handle:
            tree = ast.parse(handle.read(), path)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = package.split(".")
                if node.level > 1:
                    base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else [])) if node.level else node.module
                if target.startswith("costmap_2d_py"):
                    checks.append((target, [alias.name for alias in node.names], os.path.relpath(path, REPO)))
    code = "\n".join([
        "import importlib, sys",
        "sys.path.insert(0, %r)" % SRC,
        "missing = []",
        "for target, names, where in %r:" % checks,
        "    module = importlib.import_module(target)",
        "    missing += ['%s: %s.%s' % (where, target, n) for n in names if not hasattr(module, n) and",
        "                not (hasattr(module, '__path__') and importlib.util.find_spec(target + '.' + n))]",
        "print(missing)",
    ])
    run = subprocess.run([sys.executable, "-c", "import importlib.util\n" + code], capture_output=True, text=True,
                         cwd=REPO)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"
    assert len(checks) > 20
