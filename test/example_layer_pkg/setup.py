"""Python packaging of example_layer_pkg for catkin (catkin_python_setup reads this)."""

from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["example_layer_pkg"], package_dir={"": "src"}))
