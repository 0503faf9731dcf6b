cmake_minimum_required(VERSION 3.10)
project(msd_vo)

# Release by default: every speed figure we quote is measured with it.
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
add_compile_options(-Wall -Wextra)

# ---------------------------------------------------------------------------
# Dependencies
# ---------------------------------------------------------------------------
set(MSD_VO_ROS_COMPONENTS
  roscpp nodelet pluginlib tf2 tf2_ros tf2_eigen tf2_geometry_msgs
  cv_bridge image_transport image_geometry message_filters
  sensor_msgs nav_msgs geometry_msgs std_msgs std_srvs rosbag
  dynamic_reconfigure message_generation)
find_package(catkin REQUIRED COMPONENTS ${MSD_VO_ROS_COMPONENTS})

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options filesystem)
find_package(Threads REQUIRED)

# FLANN: Debian ships a CMake config, Ubuntu 20.04 only headers + libraries.
find_package(flann CONFIG QUIET)
if(NOT TARGET flann::flann_cpp)
  find_path(FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
  find_library(FLANN_CPP_LIBRARY flann_cpp REQUIRED)
  add_library(flann::flann_cpp UNKNOWN IMPORTED)
  set_target_properties(flann::flann_cpp PROPERTIES
    IMPORTED_LOCATION "${FLANN_CPP_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${FLANN_INCLUDE_DIR}")
endif()

# yaml-cpp exports a target on Debian 12, only variables on Ubuntu 20.04.
if(TARGET yaml-cpp)
  set(MSD_VO_YAML_LIBRARY yaml-cpp)
else()
  set(MSD_VO_YAML_LIBRARY ${YAML_CPP_LIBRARIES})
endif()

# ---------------------------------------------------------------------------
# ROS interface definitions
# ---------------------------------------------------------------------------
# (messages, services and dynamic_reconfigure are added by the ROS layer)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES msd_vo_core
  CATKIN_DEPENDS roscpp nodelet sensor_msgs nav_msgs geometry_msgs std_msgs std_srvs
  DEPENDS OpenCV EIGEN3)

# ---------------------------------------------------------------------------
# Layer 1: core (OpenCV, Eigen, FLANN, std only)
# ---------------------------------------------------------------------------
# The core gets its include path per target, never from catkin_INCLUDE_DIRS,
# and is linked with --no-undefined: a ROS symbol used in the core fails the
# link. test/core_is_ros_free.sh additionally rejects ROS includes in its
# sources, because on Debian the ROS headers live in /usr/include.
add_library(msd_vo_core SHARED
  src/core/stereo_camera.cpp
)
target_include_directories(msd_vo_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  ${OpenCV_INCLUDE_DIRS})
target_link_libraries(msd_vo_core PUBLIC
  ${OpenCV_LIBS} Eigen3::Eigen flann::flann_cpp Threads::Threads)
target_link_options(msd_vo_core PRIVATE -Wl,--no-undefined)

# ---------------------------------------------------------------------------
# Layer 2: dataset (KITTI I/O, synthetic world, YAML config) and eval
# ---------------------------------------------------------------------------

# ---------------------------------------------------------------------------
# Layer 3: ROS wrapper, nodelet, node
# ---------------------------------------------------------------------------

# ---------------------------------------------------------------------------
# Programs (devel/lib/msd_vo/, run with rosrun msd_vo NAME)
# ---------------------------------------------------------------------------

# ---------------------------------------------------------------------------
# Install
# ---------------------------------------------------------------------------
install(DIRECTORY include/${PROJECT_NAME}/
  DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(TARGETS msd_vo_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------------------
# Tests: gtest (core, dataset, eval), rostest (ROS layer)
# ---------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
endif()
