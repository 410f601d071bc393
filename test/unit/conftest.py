"""pytest set-up for the unit tier: import the package from the source tree.

Putting <repo>/src first on sys.path lets the unit tests run with or without
a catkin workspace sourced, and always against the sources under review.
"""

import os
import sys

_REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

sys.path.insert(0, os.path.join(_REPO, "src"))
# Compiled numba kernels are cached in the build space, never beside the sources.
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(_REPO, "build", "numba_cache"))
