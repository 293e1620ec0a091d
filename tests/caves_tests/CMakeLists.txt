cmake_minimum_required(VERSION 3.0.2)
project(caves_tests)
find_package(catkin REQUIRED)
catkin_package()
