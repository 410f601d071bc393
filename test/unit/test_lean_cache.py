"""kernels/lean_cache: kernels loaded from numba's cache keep bitcode bytes, not
parsed LLVM modules, and can still be linked into kernels compiled later.

Each check runs in fresh interpreters (the patch is process-wide, and a kernel
must come from the cache, not from this process's compiles): one fills a new
cache directory, the next loads from it.
"""

import os
import subprocess
import sys
import textwrap

KERNELS = textwrap.dedent("""
    import numba
    import numpy as np

    @numba.njit(cache=True)
    def scaled_sum(values, factor):
        total = 0.0
        for v in values:
            total += v * factor
        return total
    """)

LOAD = textwrap.dedent("""
    import sys
    import numba
    import numpy as np
    from costmap_2d_py.kernels import lean_cache
    lean = sys.argv[1] == "lean"
    if lean:
        assert lean_cache.install() and lean_cache.install()  # a second install is a no-op
    import lean_cache_probe as probe

    values = np.arange(5, dtype=np.float64)
    assert probe.scaled_sum(values, 2.0) == 20.0
    (cres,) = probe.scaled_sum.overloads.values()
    library = cres.library
    parsed = library._shared_module is not None
    kept = getattr(library, "_lean_bitcode", None)
    print("parsed" if parsed else "bitcode %d" % len(kept))

    # a kernel compiled now calls the cached one: numba links its module
    @numba.njit
    def twice(values):
        return probe.scaled_sum(values, 1.0) + probe.scaled_sum(values, 1.0)

    assert twice(values) == 20.0
    assert library._shared_module is not None
    assert getattr(library, "_lean_bitcode", None) is None
    print("linked")
    """)


def _run(tmp_path, script, *args):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=os.pathsep.join([str(tmp_path)] + sys.path))
    done = subprocess.run([sys.executable, "-c", script] + list(args), capture_output=True, text=True,
                          timeout=240, env=env, cwd=str(tmp_path))
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_cached_kernel_keeps_bitcode_only_and_links_on_demand(tmp_path):
    (tmp_path / "lean_cache_probe.py").write_text(KERNELS)
    # the first run compiles (and fills the cache): nothing to slim there
    assert _run(tmp_path, LOAD, "lean") == ["parsed", "linked"]
    assert os.listdir(str(tmp_path / "cache"))
    # loaded from the cache: only the bitcode is kept, and linking parses it
    out = _run(tmp_path, LOAD, "lean")
    assert out[0] == "bitcode" and int(out[1]) > 0 and out[2] == "linked"
    # numba's own behaviour without the patch: the module is parsed at load
    assert _run(tmp_path, LOAD, "plain") == ["parsed", "linked"]


def test_node_installs_it():
    from costmap_2d_py.ros import node

    source = open(node.__file__).read()
    main_body = source[source.index("def main("):]
    assert main_body.index("lean_cache.install()") < main_body.index("import rospy")
