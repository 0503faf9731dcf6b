# 3.16: Ubuntu 20.04 (ROS Noetic) ships it; Debian 11/12/13 ship 3.18/3.25/3.31.
cmake_minimum_required(VERSION 3.16)
project(msd_vo)

# Release by default: every speed figure we quote is measured with it.
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
add_compile_options(-Wall -Wextra)

# >>> options: sanitizers, fuzzing
# MSD_VO_SANITIZE="address,undefined" builds every target of the package with those sanitizers
# (scripts/run_sanitizers does so in a workspace of its own and runs the tests). UBSan is made
# fatal, so a finding fails the test that hits it. The libFuzzer targets are a separate CMake
# project built with clang: see fuzz/README.md.
set(MSD_VO_SANITIZE "" CACHE STRING "comma-separated -fsanitize= list for all targets, e.g. address,undefined")
if(MSD_VO_SANITIZE)
  set(MSD_VO_SANITIZE_FLAGS -fsanitize=${MSD_VO_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_compile_options(${MSD_VO_SANITIZE_FLAGS})
  add_link_options(${MSD_VO_SANITIZE_FLAGS})
  message(STATUS "msd_vo: sanitizers ${MSD_VO_SANITIZE}")
endif()
# <<< options: sanitizers, fuzzing

# ---------------------------------------------------------------------------
# Dependencies
# ---------------------------------------------------------------------------
set(MSD_VO_ROS_COMPONENTS
  roscpp nodelet pluginlib tf2 tf2_ros tf2_eigen tf2_geometry_msgs
  cv_bridge image_transport image_geometry message_filters
  sensor_msgs nav_msgs geometry_msgs std_msgs std_srvs rosbag
  dynamic_reconfigure diagnostic_updater diagnostic_msgs message_generation)
find_package(catkin REQUIRED COMPONENTS ${MSD_VO_ROS_COMPONENTS})

# The kd-tree matcher uses FLANN as shipped in OpenCV (opencv2/flann): see circle_matcher.cpp
# for why not the stand-alone libflann.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d flann calib3d)
# SIFT (descriptor/type: sift, the descriptor study) is in features2d from OpenCV 4.4 on; before
# that (Ubuntu 20.04 has 4.2) only in opencv_contrib's xfeatures2d (Ubuntu: libopencv-contrib-dev),
# and there among the non-free algorithms. Without it the core is built without SIFT and refuses
# the type with the reason (descriptor_extractor.h: siftUnavailableReason()). MSD_VO_WITHOUT_SIFT=ON
# builds that variant on purpose, to check it where OpenCV does have SIFT.
option(MSD_VO_WITHOUT_SIFT "build without the SIFT descriptor even where OpenCV has it" OFF)
set(MSD_VO_SIFT_SOURCE none)
if(MSD_VO_WITHOUT_SIFT)
  set(MSD_VO_SIFT_SOURCE disabled)
elseif(OpenCV_VERSION VERSION_GREATER_EQUAL 4.4)
  set(MSD_VO_SIFT_SOURCE features2d)
else()
  # (OpenCVConfig lists every installed module; xfeatures2d's SIFT may still be compiled out
  # as non-free, which the core finds out at run time.)
  if("opencv_xfeatures2d" IN_LIST OpenCV_LIB_COMPONENTS)
    set(MSD_VO_SIFT_SOURCE xfeatures2d)
  endif()
endif()
message(STATUS "msd_vo: OpenCV ${OpenCV_VERSION}, SIFT from: ${MSD_VO_SIFT_SOURCE}")
find_package(Eigen3 REQUIRED)
# Ceres: the sliding window's bundle adjustment (1.14 on Ubuntu 20.04 / Debian 11 up to 2.2; only
# API present in all of them). CERES_LIBRARIES / CERES_INCLUDE_DIRS exist in every version.
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options filesystem)
find_package(Threads REQUIRED)

# yaml-cpp exports a target on Debian 12, only variables on Ubuntu 20.04.
if(TARGET yaml-cpp)
  set(MSD_VO_YAML_LIBRARY yaml-cpp)
else()
  set(MSD_VO_YAML_LIBRARY ${YAML_CPP_LIBRARIES})
endif()

# ---------------------------------------------------------------------------
# ROS interface definitions
# ---------------------------------------------------------------------------
# >>> ros: interface definitions
# ~info (msd_vo/OdometryInfo), ~set_pose (msd_vo/SetPose) and the dynamic_reconfigure tunables
# (cfg/StereoOdometry.cfg, which must stay executable: it is its own generator).
add_message_files(FILES OdometryInfo.msg)
add_service_files(FILES SetPose.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
generate_dynamic_reconfigure_options(cfg/StereoOdometry.cfg)
# <<< ros: interface definitions

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES msd_vo_core msd_vo_dataset msd_vo_sim msd_vo_eval msd_vo_ros
  CATKIN_DEPENDS roscpp nodelet sensor_msgs nav_msgs geometry_msgs std_msgs std_srvs
    message_runtime dynamic_reconfigure diagnostic_updater
  DEPENDS OpenCV EIGEN3)

# ---------------------------------------------------------------------------
# Layer 1: core (OpenCV, Eigen, FLANN, std only)
# ---------------------------------------------------------------------------
# The core gets its include path per target, never from catkin_INCLUDE_DIRS,
# and is linked with --no-undefined: a ROS symbol used in the core fails the
# link. test/core/test_layering.cpp additionally rejects ROS includes in its
# sources, because on Debian the ROS headers live in /usr/include.
add_library(msd_vo_core SHARED
  src/core/stereo_camera.cpp
)
target_include_directories(msd_vo_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  ${OpenCV_INCLUDE_DIRS} ${CERES_INCLUDE_DIRS})
target_link_libraries(msd_vo_core PUBLIC
  opencv_core opencv_imgproc opencv_features2d opencv_flann Eigen3::Eigen Threads::Threads ${CERES_LIBRARIES})
target_link_options(msd_vo_core PRIVATE -Wl,--no-undefined)
if(MSD_VO_SIFT_SOURCE STREQUAL "features2d")
  target_compile_definitions(msd_vo_core PRIVATE MSD_VO_SIFT_FEATURES2D=1)
elseif(MSD_VO_SIFT_SOURCE STREQUAL "xfeatures2d")
  target_compile_definitions(msd_vo_core PRIVATE MSD_VO_SIFT_XFEATURES2D=1)
  target_link_libraries(msd_vo_core PRIVATE opencv_xfeatures2d)
elseif(MSD_VO_SIFT_SOURCE STREQUAL "disabled")
  target_compile_definitions(msd_vo_core PRIVATE MSD_VO_SIFT_DISABLED=1)
endif()

# >>> core: detection + MSD descriptor (target_sources(msd_vo_core PRIVATE ...))
target_sources(msd_vo_core PRIVATE
  src/core/feature_detector.cpp
  src/core/msd_descriptor.cpp
  src/core/descriptor_extractor.cpp
  src/core/gsurf_descriptor.cpp
  src/core/surf_descriptor.cpp
  src/core/opencv_descriptors.cpp)
# <<< core: detection + MSD descriptor

# >>> core: motion estimation
target_sources(msd_vo_core PRIVATE src/core/stereo_motion_estimator.cpp)
# <<< core: motion estimation

# >>> core: matching + pipeline
target_sources(msd_vo_core PRIVATE
  src/core/circle_matcher.cpp
  src/core/bucketing.cpp
  src/core/subpixel_refinement.cpp
  src/core/stereo_odometry.cpp
  src/core/sliding_window.cpp
  src/core/window_bundle_adjuster.cpp
  src/core/window_normal_equations.cpp
  src/core/parameters.cpp)
# the gyro integrator and bias estimate of the IMU-aided motion prediction (issue 13)
target_sources(msd_vo_core PRIVATE src/core/gyro_prediction.cpp)
# <<< core: matching + pipeline

# ---------------------------------------------------------------------------
# Layer 2: dataset (KITTI I/O, synthetic world, YAML config) and eval
# ---------------------------------------------------------------------------
# >>> dataset (library msd_vo_dataset)
# KITTI odometry folders (calib, times, poses, images), atomic file writing and
# the synthetic stereo town. Not ROS: it sees the core's StereoCamera only.
add_library(msd_vo_dataset SHARED
  src/dataset/atomic_file.cpp
  src/dataset/number_text.cpp
  src/dataset/pose_file.cpp
  src/dataset/kitti_sequence.cpp
  src/dataset/synthetic_world.cpp
  src/dataset/synthetic_sequence.cpp
  src/dataset/synthetic_traffic.cpp
)
# IMU files (imu.txt, KITTI raw oxts/, Tr_imu_to_cam0) and the synthetic IMU (issue 13)
target_sources(msd_vo_dataset PRIVATE src/dataset/imu_data.cpp)
target_include_directories(msd_vo_dataset PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  ${OpenCV_INCLUDE_DIRS})
target_link_libraries(msd_vo_dataset PUBLIC
  msd_vo_core opencv_core opencv_imgproc opencv_imgcodecs Eigen3::Eigen Threads::Threads)
target_link_options(msd_vo_dataset PRIVATE -Wl,--no-undefined)
install(TARGETS msd_vo_dataset
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# <<< dataset

# >>> sim (library msd_vo_sim)
# Scenarios of the synthetic world beyond the default street (make_synthetic_sequence --scenario):
# motions defined at every time, so that the synthetic IMU is their derivative. On top of the
# dataset layer (its SyntheticTrajectory, SyntheticWorld and writer).
add_library(msd_vo_sim SHARED
  src/sim/planned_motion.cpp
  src/sim/scenarios.cpp
  src/sim/traffic.cpp
)
target_include_directories(msd_vo_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(msd_vo_sim PUBLIC msd_vo_dataset)
target_link_options(msd_vo_sim PRIVATE -Wl,--no-undefined)
install(TARGETS msd_vo_sim
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# <<< sim

# >>> eval (library msd_vo_eval)
# Trajectory metrics (KITTI devkit, ATE, RPE), the top-view plot and reports. Eigen and OpenCV
# only: it takes poses in memory, so it needs neither the dataset layer nor ROS.
add_library(msd_vo_eval SHARED
  src/eval/trajectory.cpp
  src/eval/kitti_metric.cpp
  src/eval/trajectory_error.cpp
  src/eval/trajectory_plot.cpp
  src/eval/evaluation_report.cpp
  src/eval/motion_nees.cpp
)
target_include_directories(msd_vo_eval PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  ${OpenCV_INCLUDE_DIRS})
target_link_libraries(msd_vo_eval PUBLIC opencv_core opencv_imgproc opencv_imgcodecs Eigen3::Eigen)
target_link_options(msd_vo_eval PRIVATE -Wl,--no-undefined)
install(TARGETS msd_vo_eval
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# <<< eval

# ---------------------------------------------------------------------------
# Layer 3: ROS wrapper, nodelet, node
# ---------------------------------------------------------------------------
# >>> ros: wrapper, nodelet, node
# Only these targets get the ROS include paths; the core never does.
add_library(msd_vo_ros SHARED
  src/ros/conversions.cpp
  src/ros/odometry_health.cpp
  src/ros/parameter_loader.cpp
  src/ros/stereo_odometry_ros.cpp)
target_include_directories(msd_vo_ros PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION}>
  ${catkin_INCLUDE_DIRS})
target_link_libraries(msd_vo_ros PUBLIC msd_vo_core opencv_imgproc ${catkin_LIBRARIES})
# the generated message, service and dynamic_reconfigure headers
add_dependencies(msd_vo_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)

add_library(msd_vo_nodelet SHARED src/nodes/stereo_odometry_nodelet.cpp)
target_link_libraries(msd_vo_nodelet msd_vo_ros)

add_executable(stereo_odometry_node src/nodes/stereo_odometry_node.cpp)
target_link_libraries(stereo_odometry_node msd_vo_ros)

install(TARGETS msd_vo_ros msd_vo_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS stereo_odometry_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelets.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# rectify:=true loads image_proc/rectify. Debian 11's image_proc (1.15.2) declares its nodelets in
# "lib/libimage_proc", but installs the library in /usr/lib/<triplet>, where pluginlib does not
# look for that name, so the nodelet cannot load. pluginlib also tries <prefix>/lib/libimage_proc.so
# for every CMAKE_PREFIX_PATH entry: a link in this workspace's devel lib folder (on that path
# once devel/setup.bash is sourced) lets it find the library. Other releases name the path right.
set(MSD_VO_IMAGE_PROC_PLUGINS /usr/share/image_proc/nodelet_plugins.xml)
set(MSD_VO_IMAGE_PROC_LIBRARY /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libimage_proc.so)
if(EXISTS ${MSD_VO_IMAGE_PROC_PLUGINS} AND EXISTS ${MSD_VO_IMAGE_PROC_LIBRARY})
  file(READ ${MSD_VO_IMAGE_PROC_PLUGINS} MSD_VO_IMAGE_PROC_XML)
  if(MSD_VO_IMAGE_PROC_XML MATCHES "library path=\"lib/libimage_proc\""
     AND NOT EXISTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/ros/libimage_proc.so)
    file(MAKE_DIRECTORY ${CATKIN_DEVEL_PREFIX}/lib)
    execute_process(COMMAND ${CMAKE_COMMAND} -E create_symlink ${MSD_VO_IMAGE_PROC_LIBRARY}
                            ${CATKIN_DEVEL_PREFIX}/lib/libimage_proc.so)
    message(STATUS "msd_vo: image_proc's nodelets are declared in lib/libimage_proc (Debian 11): "
                   "linked ${CATKIN_DEVEL_PREFIX}/lib/libimage_proc.so for pluginlib")
  endif()
endif()

if(CATKIN_ENABLE_TESTING)
  # conversions without a ROS master
  catkin_add_gtest(test_ros_conversions test/ros/test_conversions.cpp)
  target_link_libraries(test_ros_conversions msd_vo_ros)
  # the rules of the /diagnostics report
  catkin_add_gtest(test_odometry_health test/ros/test_odometry_health.cpp)
  target_link_libraries(test_odometry_health msd_vo_ros)

  # the nodelet and the node driven by synthetic frames (renders them with the dataset layer)
  find_package(rostest REQUIRED)
  add_rostest_gtest(interface_test test/rostest/interface_nodelet.test test/rostest/interface_test.cpp)
  target_link_libraries(interface_test msd_vo_ros msd_vo_dataset)
  add_dependencies(interface_test msd_vo_nodelet stereo_odometry_node)
  add_rostest(test/rostest/interface_node.test DEPENDENCIES interface_test)
  # /diagnostics through each tracking state
  add_rostest_gtest(diagnostics_test test/rostest/diagnostics_nodelet.test test/rostest/diagnostics_test.cpp)
  target_link_libraries(diagnostics_test msd_vo_ros msd_vo_dataset)
  add_dependencies(diagnostics_test msd_vo_nodelet)
  # an image publisher that missed the first subscription: the nodelet subscribes again (Debian 11)
  add_rostest_gtest(lazy_input_test test/rostest/lazy_input_nodelet.test test/rostest/lazy_input_test.cpp)
  target_link_libraries(lazy_input_test msd_vo_ros msd_vo_dataset)
  add_dependencies(lazy_input_test msd_vo_nodelet)
endif()
# <<< ros

# ---------------------------------------------------------------------------
# Programs (devel/lib/msd_vo/, run with rosrun msd_vo NAME)
# ---------------------------------------------------------------------------
# >>> programs: make_synthetic_sequence
add_executable(make_synthetic_sequence tools/make_synthetic_sequence.cpp)
target_link_libraries(make_synthetic_sequence msd_vo_dataset msd_vo_sim Boost::program_options)
install(TARGETS make_synthetic_sequence
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# <<< programs: make_synthetic_sequence

# >>> programs: evaluate_odometry
add_executable(evaluate_odometry tools/evaluate_odometry.cpp)
target_link_libraries(evaluate_odometry msd_vo_eval msd_vo_dataset Boost::program_options)
install(TARGETS evaluate_odometry RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# <<< programs: evaluate_odometry

# >>> programs: kitti_odometry, descriptor_benchmark
# YAML parameter files (config/msd_vo.yaml) for the offline programs; the ROS node reads the
# same file through the parameter server.
target_sources(msd_vo_dataset PRIVATE src/dataset/yaml_config.cpp)
target_link_libraries(msd_vo_dataset PUBLIC ${MSD_VO_YAML_LIBRARY})
# yaml-cpp 0.6.2 (Ubuntu 20.04) gives its headers' folder only as a variable, not on its target.
if(YAML_CPP_INCLUDE_DIR)
  target_include_directories(msd_vo_dataset PRIVATE ${YAML_CPP_INCLUDE_DIR})
endif()

# >>> dataset: raw cameras (make_synthetic_sequence --raw, kitti_to_bag's raw topics)
# The lens model and the resampling are OpenCV's (calib3d: undistortPoints, initUndistortRectifyMap);
# the calibration files are camera_info YAML (yaml-cpp, as above).
target_sources(msd_vo_dataset PRIVATE src/dataset/camera_info_file.cpp src/dataset/raw_stereo_rig.cpp)
target_link_libraries(msd_vo_dataset PUBLIC opencv_calib3d)
# <<< dataset: raw cameras

add_executable(kitti_odometry tools/kitti_odometry.cpp)
target_link_libraries(kitti_odometry msd_vo_dataset msd_vo_eval Boost::program_options)
install(TARGETS kitti_odometry RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# The descriptor study (issue 5: Tables I, II and Fig. 3; scripts/run_descriptor_study).
add_executable(descriptor_benchmark benchmark/descriptor_benchmark.cpp)
target_link_libraries(descriptor_benchmark msd_vo_dataset msd_vo_eval opencv_features2d opencv_imgcodecs
  Boost::program_options)
install(TARGETS descriptor_benchmark RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# Google Benchmark of the stages (detect, describe, match, estimate) on a KITTI-size pair.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(stage_benchmark benchmark/stage_benchmark.cpp)
  target_link_libraries(stage_benchmark msd_vo_dataset msd_vo_eval benchmark::benchmark)
  # benchmark::Shutdown() came with Google Benchmark 1.6 (Debian 11 has 1.5.2, Ubuntu 20.04 1.5.1).
  if(benchmark_VERSION VERSION_GREATER_EQUAL 1.6)
    target_compile_definitions(stage_benchmark PRIVATE MSD_VO_BENCHMARK_HAS_SHUTDOWN=1)
  endif()
  install(TARGETS stage_benchmark RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  message(WARNING "Google Benchmark not found (apt install libbenchmark-dev): stage_benchmark is not built")
endif()
# <<< programs: kitti_odometry, descriptor_benchmark

# >>> programs: kitti_to_bag
# A tool, not part of the odometry: it may see ROS (rosbag, cv_bridge, tf2) like the ROS layer.
add_executable(kitti_to_bag tools/kitti_to_bag.cpp)
target_include_directories(kitti_to_bag PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(kitti_to_bag msd_vo_dataset ${catkin_LIBRARIES} Boost::program_options)
install(TARGETS kitti_to_bag RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# Recorded odometry -> KITTI poses. install(PROGRAMS), not catkin_install_python: that one also puts a
# wrapper into devel space, and rosrun would then find the script twice.
install(PROGRAMS scripts/odometry_to_kitti.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# <<< programs: kitti_to_bag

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

  # Debian 11's catkin takes gtest/gmock from cmake-extras' GMockConfig.cmake (an ExternalProject
  # named GMock) and caches GMOCK_FOUND, but the targets it links (gmock_main, gmock) exist only
  # in the configure that ran find_package(GMock). On the next configure (a second catkin_make,
  # or make re-running cmake) catkin skips the find and links "gmock_main-NOTFOUND". Forgetting
  # the cached flag makes every configure find GMock as the first one did.
  if(DEFINED CACHE{GMOCK_FOUND})
    if(TARGET gmock_main AND NOT TARGET GMock AND NOT GMOCK_MAIN_LIBRARIES)
      message(WARNING "this build folder's cache made catkin skip gmock (Debian 11's catkin): "
        "the tests cannot link in this configure; run the build again, the next configure finds it")
    endif()
    unset(GMOCK_FOUND CACHE)
  endif()

  # >>> tests: core detection + MSD descriptor
  # imgcodecs: the tests read a KITTI frame when MSD_VO_DATA is set (the core itself reads no files).
  catkin_add_gtest(test_feature_detector test/core/test_feature_detector.cpp)
  target_link_libraries(test_feature_detector msd_vo_core opencv_imgcodecs)
  catkin_add_gtest(test_msd_descriptor test/core/test_msd_descriptor.cpp)
  target_link_libraries(test_msd_descriptor msd_vo_core opencv_imgcodecs)
  # every descriptor's contract, known values, and the pipeline with each on a synthetic drive (dataset layer)
  catkin_add_gtest(test_descriptors test/core/test_descriptors.cpp)
  target_link_libraries(test_descriptors msd_vo_core msd_vo_dataset)
  if(MSD_VO_WITHOUT_SIFT)
    target_compile_definitions(test_descriptors PRIVATE MSD_VO_TEST_SIFT_DISABLED_ON_PURPOSE=1)
  endif()
  # <<< tests: core detection + MSD descriptor

  # >>> tests: core motion estimation
  catkin_add_gtest(test_stereo_motion_estimator test/core/test_stereo_motion_estimator.cpp)
  target_link_libraries(test_stereo_motion_estimator msd_vo_core)
  # <<< tests: core motion estimation

  # >>> tests: core matching + pipeline
  catkin_add_gtest(test_layering test/core/test_layering.cpp)
  if(TARGET test_layering)
    target_compile_definitions(test_layering PRIVATE MSD_VO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  catkin_add_gtest(test_circle_matcher test/core/test_circle_matcher.cpp)
  target_link_libraries(test_circle_matcher msd_vo_core)
  catkin_add_gtest(test_bucketing test/core/test_bucketing.cpp)
  target_link_libraries(test_bucketing msd_vo_core)
  catkin_add_gtest(test_subpixel_refinement test/core/test_subpixel_refinement.cpp)
  target_link_libraries(test_subpixel_refinement msd_vo_core)
  # the pipeline on synthetic frames rendered in memory (dataset layer), scored with the KITTI metric
  catkin_add_gtest(test_stereo_odometry test/core/test_stereo_odometry.cpp)
  target_link_libraries(test_stereo_odometry msd_vo_core msd_vo_dataset msd_vo_eval)
  # the sliding window: cost Jacobians, bundle adjustment, planted fallbacks, the window in the pipeline
  catkin_add_gtest(test_sliding_window test/core/test_sliding_window.cpp)
  target_link_libraries(test_sliding_window msd_vo_core msd_vo_dataset msd_vo_eval)
  # the gyro integrator, its bias estimate and bad gyro samples (no images)
  catkin_add_gtest(test_gyro_prediction test/core/test_gyro_prediction.cpp)
  target_link_libraries(test_gyro_prediction msd_vo_core)
  # the IMU-aided prediction in the pipeline: synthetic drives with their exact gyro (dataset, sim)
  catkin_add_gtest(test_imu_prediction test/core/test_imu_prediction.cpp)
  target_link_libraries(test_imu_prediction msd_vo_core msd_vo_dataset msd_vo_sim)
  # the synthetic IMU, the scenarios' continuous motions, imu.txt and the KITTI oxts/ reader
  catkin_add_gtest(test_synthetic_imu test/dataset/test_synthetic_imu.cpp)
  target_link_libraries(test_synthetic_imu msd_vo_dataset msd_vo_sim)
  # the traffic scenario's cars (issue 12)
  catkin_add_gtest(test_synthetic_traffic test/dataset/test_synthetic_traffic.cpp)
  target_link_libraries(test_synthetic_traffic msd_vo_dataset msd_vo_sim)
  # the shipped config/msd_vo.yaml must equal the built-in defaults
  catkin_add_gtest(test_yaml_config test/dataset/test_yaml_config.cpp)
  target_link_libraries(test_yaml_config msd_vo_dataset)
  target_compile_definitions(test_yaml_config PRIVATE MSD_VO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # runs the kitti_odometry program on a sequence written by make_synthetic_sequence
  catkin_add_gtest(test_kitti_odometry test/tools/test_kitti_odometry.cpp)
  add_dependencies(test_kitti_odometry kitti_odometry make_synthetic_sequence)
  target_link_libraries(test_kitti_odometry msd_vo_dataset)  # kittiImageName
  target_compile_definitions(test_kitti_odometry PRIVATE
    MSD_VO_KITTI_ODOMETRY="$<TARGET_FILE:kitti_odometry>"
    MSD_VO_MAKE_SYNTHETIC_SEQUENCE="$<TARGET_FILE:make_synthetic_sequence>")
  # <<< tests: core matching + pipeline

  # >>> tests: scripts
  # The shell checks of test/scripts (package.xml's rosdep keys against scripts/common.sh, ...).
  catkin_add_gtest(test_scripts test/scripts/test_scripts.cpp)
  target_compile_definitions(test_scripts PRIVATE MSD_VO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # <<< tests: scripts

  # >>> tests: dataset
  # The real-data tests read MSD_VO_DATA and skip without it.
  catkin_add_gtest(msd_vo_dataset_test
    test/dataset/dataset_test_main.cpp
    test/dataset/test_kitti_sequence.cpp
    test/dataset/test_number_text.cpp
    test/dataset/test_pose_file.cpp
    test/dataset/test_synthetic_world.cpp
    test/dataset/test_refinement_on_street.cpp
    test/dataset/test_synthetic_sequence.cpp
    test/dataset/test_raw_stereo_rig.cpp
    test/dataset/test_real_data.cpp)
  target_link_libraries(msd_vo_dataset_test msd_vo_dataset opencv_imgcodecs Threads::Threads)
  # <<< tests: dataset

  # >>> tests: eval
  catkin_add_gtest(msd_vo_eval_test
    test/eval/eval_test_main.cpp
    test/eval/test_trajectory_metrics.cpp
    test/eval/test_trajectory_plot.cpp
    test/eval/test_pose_file_evaluation.cpp)
  # pose files come through the dataset layer; the data-driven cases need MSD_VO_DATA
  target_link_libraries(msd_vo_eval_test msd_vo_eval msd_vo_dataset Threads::Threads)
  # <<< tests: eval

  # >>> tests: tools (descriptor_benchmark)
  # runs the descriptor study program on a small sequence written by make_synthetic_sequence
  catkin_add_gtest(test_descriptor_benchmark test/tools/test_descriptor_benchmark.cpp)
  if(TARGET test_descriptor_benchmark)
    add_dependencies(test_descriptor_benchmark descriptor_benchmark make_synthetic_sequence)
    target_link_libraries(test_descriptor_benchmark msd_vo_core opencv_imgcodecs)
    target_compile_definitions(test_descriptor_benchmark PRIVATE
      MSD_VO_DESCRIPTOR_BENCHMARK="$<TARGET_FILE:descriptor_benchmark>"
      MSD_VO_MAKE_SYNTHETIC_SEQUENCE="$<TARGET_FILE:make_synthetic_sequence>")
  endif()
  # <<< tests: tools (descriptor_benchmark)

  # >>> tests: rostest bags
  # Bag-driven regression tests (test/rostest/bag_regression.py): each run renders its sequence,
  # writes the bag with kitti_to_bag, plays it through the nodelet or node and compares with the
  # offline runner, so they need these programs built. bag_kitti_raw needs MSD_VO_DATA (skips without).
  set(MSD_VO_BAG_TEST_PROGRAMS make_synthetic_sequence kitti_to_bag kitti_odometry evaluate_odometry)
  add_rostest(test/rostest/bag_nodelet.test DEPENDENCIES ${MSD_VO_BAG_TEST_PROGRAMS} msd_vo_nodelet)
  add_rostest(test/rostest/bag_node.test DEPENDENCIES ${MSD_VO_BAG_TEST_PROGRAMS} stereo_odometry_node)
  add_rostest(test/rostest/bag_kitti_raw.test DEPENDENCIES ${MSD_VO_BAG_TEST_PROGRAMS} msd_vo_nodelet)
  # the gyro-aided prediction from a bag with /imu/data (a fast-turn sequence with its IMU)
  add_rostest(test/rostest/bag_imu.test DEPENDENCIES ${MSD_VO_BAG_TEST_PROGRAMS} msd_vo_nodelet)
  # <<< tests: rostest bags

  # >>> tests: rostest raw bags
  # A raw synthetic bag (make_synthetic_sequence --raw) through image_proc/rectify in the nodelet's
  # manager (stereo_odometry.launch rectify:=true), and the same bag unrectified.
  add_rostest(test/rostest/bag_raw_rectify.test DEPENDENCIES ${MSD_VO_BAG_TEST_PROGRAMS} msd_vo_nodelet)
  add_rostest(test/rostest/bag_raw_unrectified.test DEPENDENCIES ${MSD_VO_BAG_TEST_PROGRAMS} msd_vo_nodelet)
  # <<< tests: rostest raw bags

  # >>> tests: robustness (ros)
  # Bad images, camera_info and streams, a burst and texture loss through the nodelet (each case:
  # the defined result, the /rosout message, recovery; the manager survives).
  add_rostest_gtest(robustness_test test/rostest/robustness_nodelet.test test/rostest/robustness_test.cpp)
  target_link_libraries(robustness_test msd_vo_ros msd_vo_dataset)
  add_dependencies(robustness_test msd_vo_nodelet)
  # the gyro-aided prediction through the nodelet: ~imu, the IMU mounting from tf, bad IMU input
  add_rostest_gtest(imu_test test/rostest/imu_nodelet.test test/rostest/imu_test.cpp)
  target_link_libraries(imu_test msd_vo_ros msd_vo_dataset msd_vo_sim)
  add_dependencies(imu_test msd_vo_nodelet)
  # 20,000 frames through the nodelet: memory and time per frame at the start and the end
  add_rostest_gtest(long_run_test test/rostest/long_run.test test/rostest/long_run_test.cpp)
  target_link_libraries(long_run_test msd_vo_ros msd_vo_dataset)
  add_dependencies(long_run_test msd_vo_nodelet)
  # the same generated bag twice into two instances of the nodelet: bit-identical odometry
  add_rostest(test/rostest/bag_determinism.test DEPENDENCIES make_synthetic_sequence kitti_to_bag msd_vo_nodelet)
  # <<< tests: robustness (ros)

  # >>> tests: robustness (core, offline faults)
  # Bad images, stamps, texture loss and every parameter's range check, on frames rendered in memory.
  catkin_add_gtest(test_robustness test/core/test_robustness.cpp)
  target_link_libraries(test_robustness msd_vo_core msd_vo_dataset msd_vo_sim)
  # The programs on broken folders, bad --set values and SIGINT / SIGTERM in the middle of a run.
  catkin_add_gtest(test_offline_faults test/tools/test_offline_faults.cpp)
  target_link_libraries(test_offline_faults msd_vo_core)
  add_dependencies(test_offline_faults kitti_odometry make_synthetic_sequence evaluate_odometry kitti_to_bag)
  target_compile_definitions(test_offline_faults PRIVATE
    MSD_VO_KITTI_ODOMETRY="$<TARGET_FILE:kitti_odometry>"
    MSD_VO_MAKE_SYNTHETIC_SEQUENCE="$<TARGET_FILE:make_synthetic_sequence>"
    MSD_VO_EVALUATE_ODOMETRY="$<TARGET_FILE:evaluate_odometry>"
    MSD_VO_KITTI_TO_BAG="$<TARGET_FILE:kitti_to_bag>")
  # <<< tests: robustness (core, offline faults)
endif()
