cmake_minimum_required(VERSION 3.0.2)
project(caves_bridge)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS nodes/engage nodes/fake_fcu nodes/fcu_bridge nodes/fcu_check
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
