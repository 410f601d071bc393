"""Python packaging of costmap_2d_py for catkin (catkin_python_setup reads this)."""

from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=[
        "costmap_2d_py",
        "costmap_2d_py.filters",
        "costmap_2d_py.kernels",
        "costmap_2d_py.layers",
        "costmap_2d_py.ros",
        "costmap_2d_py.sim",
        "costmap_2d_py.tools",
    ],
    package_dir={"": "src"},
))
