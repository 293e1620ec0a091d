cmake_minimum_required(VERSION 3.0.2)
project(caves_control)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS nodes/mission_planner nodes/mounting_tf nodes/vet_controller
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
