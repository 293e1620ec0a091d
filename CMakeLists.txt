# Top-level CMakeLists.txt of the CAVES catkin workspace: the repo root is the source space and
# the packages live under src/. Configured by `make build` (see Makefile).
cmake_minimum_required(VERSION 3.0.2)
project(caves_workspace)
set(CATKIN_TOPLEVEL TRUE)
# As catkin's own toplevel.cmake: makes find_package(catkin) define catkin_workspace().
set(CATKIN_TOPLEVEL_FIND_PACKAGE TRUE)
find_package(catkin REQUIRED NO_POLICY_SCOPE)
unset(CATKIN_TOPLEVEL_FIND_PACKAGE)
catkin_workspace()
