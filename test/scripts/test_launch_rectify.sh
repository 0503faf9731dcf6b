#!/usr/bin/env bash
# launch/stereo_odometry.launch with rectify:=true (raw cameras): one image_proc/rectify nodelet per
# camera in the odometry's own manager, wired raw_image + camera_info -> image -> odometry; with
# standalone:=true a manager is still started for the rectifiers; with manager:=NAME everything
# joins that manager; the odometry is told that its camera_info is the raw one
# (images_rectified_upstream); kitti.launch rectify:=true plays a raw bag into them; use_imu and
# imu set imu/enabled and remap ~imu.
# roslaunch --nodes / --args / --dump-params start no node.
# Exit 77 without roslaunch.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/launch_checks.sh"
launch="${root}/launch/stereo_odometry.launch"

nodes() { roslaunch --nodes "${launch}" "$@" 2>&1 | sort | tr '\n' ' ' | sed 's/ $//'; }
# The command line of node $1, without the executable's folder.
args() { local node="$1"; shift; roslaunch --args "${node}" "${launch}" "$@" 2>&1 | sed 's|^[^ ]*/||'; }
param() { local name="$1"; shift; roslaunch --dump-params "${launch}" "$@" 2>&1 | sed -n "s|^${name}: *||p"; }

check "rectify:=true starts a manager, two rectifiers and the odometry nodelet" "$(nodes rectify:=true)" \
  "/stereo_odometry /stereo_odometry_manager /stereo_odometry_rectify_left /stereo_odometry_rectify_right"
check "the left rectifier loads into the odometry's manager, image_raw -> image_rect" \
  "$(args /stereo_odometry_rectify_left rectify:=true)" \
  "nodelet load image_proc/rectify stereo_odometry_manager image_mono:=stereo/left/image_raw image_rect:=stereo/left/image_rect __name:=stereo_odometry_rectify_left"
check "the right rectifier too" "$(args /stereo_odometry_rectify_right rectify:=true)" \
  "nodelet load image_proc/rectify stereo_odometry_manager image_mono:=stereo/right/image_raw image_rect:=stereo/right/image_rect __name:=stereo_odometry_rectify_right"
check "the odometry nodelet is in the same manager and reads the rectified images" \
  "$(args /stereo_odometry rectify:=true)" \
  "nodelet load msd_vo/StereoOdometryNodelet stereo_odometry_manager left/image_rect:=stereo/left/image_rect right/image_rect:=stereo/right/image_rect left/camera_info:=stereo/left/camera_info right/camera_info:=stereo/right/camera_info stereo_odometry/imu:=/imu/data __name:=stereo_odometry"
check "rectify:=true tells the odometry that D belongs to the raw image" \
  "$(param /stereo_odometry/images_rectified_upstream rectify:=true)" "true"
check "rectify:=false does not" "$(param /stereo_odometry/images_rectified_upstream)" "false"
check "the rectifiers interpolate bicubically by default" \
  "$(param /stereo_odometry_rectify_left/interpolation rectify:=true)" "2"
check "a driver's topic names are arguments" \
  "$(args /stereo_odometry_rectify_left rectify:=true stereo:=/cams left:=cam0 raw_image:=image_mono)" \
  "nodelet load image_proc/rectify stereo_odometry_manager image_mono:=/cams/cam0/image_mono image_rect:=/cams/cam0/image_rect __name:=stereo_odometry_rectify_left"
check "standalone:=true rectify:=true still starts a manager, for the rectifiers" \
  "$(nodes rectify:=true standalone:=true)" \
  "/stereo_odometry /stereo_odometry_manager /stereo_odometry_rectify_left /stereo_odometry_rectify_right"
check "and the node subscribes to their output" "$(args /stereo_odometry rectify:=true standalone:=true)" \
  "stereo_odometry_node left/image_rect:=stereo/left/image_rect right/image_rect:=stereo/right/image_rect left/camera_info:=stereo/left/camera_info right/camera_info:=stereo/right/camera_info stereo_odometry/imu:=/imu/data __name:=stereo_odometry"
check "standalone:=true without rectify starts no manager" "$(nodes standalone:=true)" "/stereo_odometry"
check "manager:=NAME: no manager of its own, the rectifiers join NAME" \
  "$(nodes rectify:=true manager:=/camera_manager)" \
  "/stereo_odometry /stereo_odometry_rectify_left /stereo_odometry_rectify_right"
check "the left rectifier in NAME" "$(args /stereo_odometry_rectify_left rectify:=true manager:=/camera_manager)" \
  "nodelet load image_proc/rectify /camera_manager image_mono:=stereo/left/image_raw image_rect:=stereo/left/image_rect __name:=stereo_odometry_rectify_left"
check "use_imu:=true turns the gyro-aided prediction on" "$(param /stereo_odometry/imu/enabled use_imu:=true)" "true"
check "it is off by default" "$(param /stereo_odometry/imu/enabled)" "false"
check "imu:=TOPIC remaps the odometry's ~imu" \
  "$(args /stereo_odometry use_imu:=true imu:=/xsens/imu | grep -o 'stereo_odometry/imu:=[^ ]*')" \
  "stereo_odometry/imu:=/xsens/imu"
kitti="${root}/launch/kitti.launch"
check "kitti.launch rectify:=true plays a raw bag into the rectifiers" \
  "$(roslaunch --nodes "${kitti}" bag:=/tmp/raw.bag rectify:=true rviz:=false 2>&1 | sort | tr '\n' ' ' | sed 's/ $//')" \
  "/player /stereo_odometry /stereo_odometry_manager /stereo_odometry_rectify_left /stereo_odometry_rectify_right"
check "with the bag's image_raw topics" \
  "$(roslaunch --args /player "${kitti}" bag:=/tmp/raw.bag rectify:=true 2>&1 | grep -o '/stereo/[a-z]*/image_[a-z]*:=[^ ]*' | tr '\n' ' ' | sed 's/ $//')" \
  "/stereo/left/image_raw:=/stereo/left/image_raw /stereo/right/image_raw:=/stereo/right/image_raw"
exit "${status}"
