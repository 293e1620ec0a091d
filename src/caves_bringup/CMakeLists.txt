cmake_minimum_required(VERSION 3.0.2)
project(caves_bringup)

find_package(catkin REQUIRED)
catkin_package()

# launch/ reads config/ as $(dirname)/../config and runs $(find caves_bringup)/launch_value: the
# same in the source tree (devel space) and in an install space
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
catkin_install_python(PROGRAMS scripts/launch_value DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
