cmake_minimum_required(VERSION 3.0.2)
project(caves_sim)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
catkin_python_setup()
catkin_package(INCLUDE_DIRS include LIBRARIES ${PROJECT_NAME}_fossen ${PROJECT_NAME}_render
               DEPENDS OpenCV)

# Fossen's model and RK4 (loaded by caves_sim.vehicles through ctypes). No fused multiply-add:
# the same results on x86-64 and on aarch64.
add_library(${PROJECT_NAME}_fossen SHARED src/fossen.cpp)
target_include_directories(${PROJECT_NAME}_fossen PRIVATE include)
target_compile_options(${PROJECT_NAME}_fossen PRIVATE -ffp-contract=off)

# Render mode's image formation (loaded by caves_sim.render through ctypes).
add_library(${PROJECT_NAME}_render SHARED src/render.cpp)
target_include_directories(${PROJECT_NAME}_render PRIVATE include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_render ${OpenCV_LIBS})
target_compile_options(${PROJECT_NAME}_render PRIVATE -fno-math-errno)   # vectorised sqrt

install(TARGETS ${PROJECT_NAME}_fossen ${PROJECT_NAME}_render LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
catkin_install_python(PROGRAMS nodes/physics DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
