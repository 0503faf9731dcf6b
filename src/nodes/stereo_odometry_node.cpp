// stereo_odometry_node: the msd_vo stereo odometry as a standalone node (the same
// StereoOdometryRos as the nodelet msd_vo/StereoOdometryNodelet).

#include "msd_vo/ros/stereo_odometry_ros.h"

#include <ros/ros.h>

#include <cstring>
#include <exception>
#include <iostream>

int main(int argc, char** argv)
{
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0)
    {
      std::cout << "Usage: rosrun msd_vo stereo_odometry_node [ROS remappings and _param:=value ...]\n\n"
                   "Stereo visual odometry on a rectified stereo pair. Subscribes left/image_rect,\n"
                   "right/image_rect, left/camera_info, right/camera_info (remap them, e.g.\n"
                   "left/image_rect:=/stereo/left/image_rect); publishes ~odometry, ~pose, ~path, ~info,\n"
                   "~point_cloud, ~features_image and tf odom -> base_link; services ~reset_pose, ~set_pose.\n"
                   "Parameters: the sections of config/msd_vo.yaml in the private namespace (load them with\n"
                   "rosparam, as launch/stereo_odometry.launch does) and ~odom_frame_id, ~base_frame_id,\n"
                   "~publish_tf, ~invert_tf, ~approximate_sync, ~queue_size, ~path_max_length, ~tf_timeout,\n"
                   "~mono16_max, ~sync_check_period (s between warnings when no synchronised set arrives),\n"
                   "~images_rectified_upstream (the images come from image_proc with the raw camera_info:\n"
                   "its non-zero D is expected, no warning; stereo_odometry.launch rectify:=true sets it).\n"
                   "The nodelet msd_vo/StereoOdometryNodelet does the same in a manager.\n\n"
                   "Exit status: 0 after shutdown, 1 invalid configuration (the log names the parameter).\n";
      return 0;
    }
  }
  ros::init(argc, argv, "stereo_odometry");
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  try
  {
    msd_vo::StereoOdometryRos odometry(nh, private_nh, ros::this_node::getName());
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("error: %s", e.what());
    return 1;
  }
  return 0;
}
