# Build description of example_layer_pkg: Python only, the layer module and its manifest.
cmake_minimum_required(VERSION 3.0.2)
project(example_layer_pkg)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

install(FILES plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
