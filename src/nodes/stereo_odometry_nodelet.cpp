// The msd_vo stereo odometry as a nodelet: a thin shell around StereoOdometryRos.

#include "msd_vo/ros/stereo_odometry_ros.h"

#include <nodelet/nodelet.h>
#if __has_include(<pluginlib/class_list_macros.hpp>)
#include <pluginlib/class_list_macros.hpp>
#else
#include <pluginlib/class_list_macros.h>
#endif

#include <memory>
#include <stdexcept>

namespace msd_vo
{

class StereoOdometryNodelet : public nodelet::Nodelet
{
private:
  void onInit() override
  {
    try
    {
      odometry_ = std::make_unique<StereoOdometryRos>(getNodeHandle(), getPrivateNodeHandle(), getName());
    }
    catch (const std::exception& e)
    {
      // A nodelet cannot exit its manager: it stays loaded, inert, with the reason in the log.
      NODELET_FATAL("%s", e.what());
    }
  }

  std::unique_ptr<StereoOdometryRos> odometry_;
};

}  // namespace msd_vo

PLUGINLIB_EXPORT_CLASS(msd_vo::StereoOdometryNodelet, nodelet::Nodelet)
