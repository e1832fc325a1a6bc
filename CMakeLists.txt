# The catkin workspace of the ActiveShuttle DevKit stack.
#
# The repository root is the workspace source space: catkin_workspace() finds
# every package under src/ (folders holding a CATKIN_IGNORE file, like the
# venv and the build trees, are skipped). Build it with `make build`, which
# configures this file into build/ and the devel space into devel/.
cmake_minimum_required(VERSION 3.10)
project(activeshuttle_devkit_ws)

find_package(catkin REQUIRED)
catkin_workspace()
