cmake_minimum_required(VERSION 3.0.2)
project(caves_vision)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS
  camera_info_manager caves_msgs cv_bridge diagnostic_updater geometry_msgs image_transport nodelet
  pluginlib roscpp sensor_msgs)
find_package(apriltag REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc videoio)

catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelet
  CATKIN_DEPENDS camera_info_manager caves_msgs cv_bridge diagnostic_updater geometry_msgs image_transport nodelet
                 pluginlib roscpp sensor_msgs
  DEPENDS OpenCV
)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# The core: libapriltag without ROS.
add_library(${PROJECT_NAME}_core src/code_check.cpp src/contrast.cpp src/dark_squares.cpp
  src/edge_fit.cpp src/tag_detector_core.cpp)
target_link_libraries(${PROJECT_NAME}_core apriltag::apriltag ${OpenCV_LIBS})

# The core for ctypes (caves_vision.detector): the simulator's render path and caves detect.
add_library(${PROJECT_NAME}_c SHARED src/detector_c_api.cpp)
target_link_libraries(${PROJECT_NAME}_c ${PROJECT_NAME}_core)
set_target_properties(${PROJECT_NAME}_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(${PROJECT_NAME}_nodelet src/camera_driver_nodelet.cpp src/debug_image.cpp
  src/tag_detector_nodelet.cpp)
add_dependencies(${PROJECT_NAME}_nodelet ${catkin_EXPORTED_TARGETS})
target_link_libraries(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBS})

add_executable(tag_detector_node src/tag_detector_node.cpp)
target_link_libraries(tag_detector_node ${catkin_LIBRARIES})

add_executable(caves_detect src/detect_cli.cpp)
target_link_libraries(caves_detect ${PROJECT_NAME}_core ${OpenCV_LIBS})

add_executable(bench_detector bench/bench_detector.cpp)
target_include_directories(bench_detector PRIVATE test)
target_link_libraries(bench_detector ${PROJECT_NAME}_core apriltag::apriltag ${OpenCV_LIBS})

install(TARGETS ${PROJECT_NAME}_c ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS bench_detector caves_detect tag_detector_node
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # The real photographs are the repository's test data (tests/data; CAVES_TEST_DATA_DIR overrides).
  get_filename_component(CAVES_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../tests/data" ABSOLUTE)
  catkin_add_gtest(gtest_tag_detector_core test/test_core.cpp)
  target_compile_definitions(gtest_tag_detector_core PRIVATE
    CAVES_DEFAULT_TEST_DATA_DIR="${CAVES_TEST_DATA_DIR}")
  target_link_libraries(gtest_tag_detector_core ${PROJECT_NAME}_core apriltag::apriltag
    ${OpenCV_LIBS})
  catkin_add_gtest(gtest_edge_fit test/test_edge_fit.cpp)
  target_link_libraries(gtest_edge_fit ${PROJECT_NAME}_core apriltag::apriltag ${OpenCV_LIBS})
  catkin_add_gtest(gtest_code_acquisition test/test_code_acquisition.cpp)
  target_link_libraries(gtest_code_acquisition ${PROJECT_NAME}_core apriltag::apriltag
    ${OpenCV_LIBS})
  catkin_add_gtest(gtest_frame_stamp test/test_frame_stamp.cpp)
  # needs a master: run by tests/caves_tests/detector_nodelet_load.test, not with the gtest_*
  catkin_add_executable_with_gtest(rostest_detector_nodelet_load test/test_nodelet_load.cpp
    EXCLUDE_FROM_ALL)
  add_dependencies(tests rostest_detector_nodelet_load)
  add_dependencies(rostest_detector_nodelet_load ${PROJECT_NAME}_nodelet)
  target_link_libraries(rostest_detector_nodelet_load ${catkin_LIBRARIES})
endif()
