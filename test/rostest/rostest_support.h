// What the rostest programs (interface_test, robustness_test, imu_test, diagnostics_test,
// lazy_input_test, long_run_test) share: the rendered synthetic frames, stereo messages and their
// publishers as a camera driver has them, the pid and memory of the node under test, a recorder of
// what it publishes and logs, and a main() that spins while the tests run.

#ifndef MSD_VO_TEST_ROSTEST_ROSTEST_SUPPORT_H
#define MSD_VO_TEST_ROSTEST_ROSTEST_SUPPORT_H

#include "msd_vo/OdometryInfo.h"
#include "msd_vo/dataset/synthetic_sequence.h"

#include <geometry_msgs/Pose.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_eigen/tf2_eigen.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include <opencv2/core.hpp>

#include <Eigen/Geometry>

#include <cstddef>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace msd_vo
{
namespace test
{

constexpr double kDeadline = 20.0;  // [s] for anything the node under test should do

/// Waits (wall time) until @p done() holds or @p seconds pass; returns done().
inline bool waitFor(const std::function<bool()>& done, double seconds = kDeadline)
{
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
  while (ros::ok() && ros::WallTime::now() < end)
  {
    if (done())
      return true;
    ros::WallDuration(0.005).sleep();
  }
  return done();
}

inline Eigen::Isometry3d toEigen(const geometry_msgs::Pose& pose)
{
  Eigen::Isometry3d T;
  tf2::fromMsg(pose, T);
  return T;
}

/// The default synthetic drive rendered in memory, @p width x @p height cut from the middle of the
/// KITTI-like camera, @p frames frames.
struct SyntheticFrames
{
  SyntheticSequenceOptions options;
  std::vector<cv::Mat> left;
  std::vector<cv::Mat> right;
  std::vector<Eigen::Isometry3d> ground_truth;  // left camera i in the frame of left camera 0

  SyntheticFrames(int width, int height, int frames)
  {
    options.cropImages(width, height);
    options.frames = frames;
    const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
    const SyntheticWorld world = makeSyntheticWorld(options, trajectory);
    left.resize(static_cast<std::size_t>(frames));
    right.resize(static_cast<std::size_t>(frames));
    for (std::size_t i = 0; i < left.size(); ++i)
      renderSyntheticFrame(world, options, trajectory, i, left[i], right[i]);
    ground_truth = trajectory.groundTruth();
  }
};

/// @p image as a sensor_msgs/Image of @p encoding (the data as it is, rows packed).
inline sensor_msgs::ImagePtr toImage(const cv::Mat& image, const std::string& encoding, const ros::Time& stamp,
                                     const std::string& frame)
{
  auto msg = boost::make_shared<sensor_msgs::Image>();
  msg->header.stamp = stamp;
  msg->header.frame_id = frame;
  msg->encoding = encoding;
  msg->width = static_cast<unsigned>(image.cols);
  msg->height = static_cast<unsigned>(image.rows);
  msg->step = static_cast<unsigned>(image.cols * image.elemSize());
  const cv::Mat contiguous = image.isContinuous() ? image : image.clone();
  if (!contiguous.empty())
    msg->data.assign(contiguous.datastart, contiguous.dataend);
  return msg;
}

/// A complete camera_info of a rectified camera (K, R, P, D zero, plumb_bob); @p tx = P[3] [px * m].
inline sensor_msgs::CameraInfoPtr makeCameraInfo(const StereoCamera& c, int width, int height, double tx,
                                                 const ros::Time& stamp, const std::string& frame)
{
  auto info = boost::make_shared<sensor_msgs::CameraInfo>();
  info->header.stamp = stamp;
  info->header.frame_id = frame;
  info->width = static_cast<unsigned>(width);
  info->height = static_cast<unsigned>(height);
  info->distortion_model = "plumb_bob";
  info->D.assign(5, 0.0);
  info->K = { c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0 };
  info->R = { 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 };
  info->P = { c.fx, 0.0, c.cx, tx, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0 };
  return info;
}

/// The four topics of a rectified stereo camera under a namespace (left|right/image_rect and
/// left|right/camera_info), as a camera driver advertises them.
struct StereoPublishers
{
  ros::Publisher left;
  ros::Publisher right;
  ros::Publisher left_info;
  ros::Publisher right_info;

  /// Advertises the four topics under @p stereo; @p left_connect and @p right_connect (may be
  /// empty) are called when a subscriber connects to an image topic.
  void advertise(ros::NodeHandle& nh, const std::string& stereo, uint32_t queue_size,
                 const ros::SubscriberStatusCallback& left_connect = {},
                 const ros::SubscriberStatusCallback& right_connect = {})
  {
    left = nh.advertise<sensor_msgs::Image>(stereo + "/left/image_rect", queue_size, left_connect);
    right = nh.advertise<sensor_msgs::Image>(stereo + "/right/image_rect", queue_size, right_connect);
    left_info = nh.advertise<sensor_msgs::CameraInfo>(stereo + "/left/camera_info", queue_size);
    right_info = nh.advertise<sensor_msgs::CameraInfo>(stereo + "/right/camera_info", queue_size);
  }

  /// Every topic has a subscriber.
  bool connected() const
  {
    return left.getNumSubscribers() > 0 && right.getNumSubscribers() > 0 && left_info.getNumSubscribers() > 0 &&
           right_info.getNumSubscribers() > 0;
  }

  /// The camera_info pair of @p camera for @p width x @p height images; the right camera's P[3] is
  /// -fx * @p baseline (pass 0 for a broken calibration).
  void publishInfo(const StereoCamera& camera, int width, int height, double baseline, const ros::Time& stamp)
  {
    left_info.publish(makeCameraInfo(camera, width, height, 0.0, stamp, "camera_left_optical"));
    right_info.publish(makeCameraInfo(camera, width, height, -camera.fx * baseline, stamp, "camera_right_optical"));
  }

  /// One mono8 image pair and its camera_info (publishInfo with the camera's own baseline).
  void publish(const cv::Mat& left_image, const cv::Mat& right_image, const StereoCamera& camera,
               const ros::Time& stamp)
  {
    left.publish(toImage(left_image, "mono8", stamp, "camera_left_optical"));
    right.publish(toImage(right_image, "mono8", stamp, "camera_right_optical"));
    publishInfo(camera, left_image.cols, left_image.rows, camera.baseline, stamp);
  }
};

/// The pid of @p node from its XML-RPC server (the master's lookupNode, then getPid); -1 on failure.
inline int pidOf(const std::string& node)
{
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, result, payload, true))
    return -1;
  std::string host;
  uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port))
    return -1;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue request, response;
  request[0] = ros::this_node::getName();
  if (!client.execute("getPid", request, response) || response.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      response.size() < 3)
    return -1;
  return static_cast<int>(response[2]);
}

/// A field of /proc/PID/status in kB (VmRSS, VmHWM, ...); -1 when the process is gone.
inline long procStatusKb(int pid, const std::string& field)
{
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
  {
    if (line.compare(0, field.size() + 1, field + ":") == 0)
      return std::stol(line.substr(field.size() + 1));
  }
  return -1;
}

/// What the node under test publishes on ~odometry and ~info, and what /rosout carries, in order of
/// arrival; read the vectors with the mutex held.
struct OutputRecorder
{
  std::mutex mutex;
  std::vector<nav_msgs::Odometry> odometry;
  std::vector<msd_vo::OdometryInfo> info;
  std::vector<rosgraph_msgs::Log> log;
  ros::Subscriber odometry_sub;
  ros::Subscriber info_sub;
  ros::Subscriber rosout_sub;

  /// Subscribes to @p node's ~odometry and ~info and to /rosout, @p queue_size messages each.
  void subscribe(ros::NodeHandle& nh, const std::string& node, uint32_t queue_size)
  {
    odometry_sub = nh.subscribe<nav_msgs::Odometry>(node + "/odometry", queue_size,
                                                    [this](const nav_msgs::OdometryConstPtr& msg) {
                                                      std::lock_guard<std::mutex> lock(mutex);
                                                      odometry.push_back(*msg);
                                                    });
    info_sub = nh.subscribe<msd_vo::OdometryInfo>(node + "/info", queue_size,
                                                  [this](const msd_vo::OdometryInfoConstPtr& msg) {
                                                    std::lock_guard<std::mutex> lock(mutex);
                                                    info.push_back(*msg);
                                                  });
    rosout_sub = nh.subscribe<rosgraph_msgs::Log>("/rosout", queue_size, [this](const rosgraph_msgs::LogConstPtr& msg) {
      std::lock_guard<std::mutex> lock(mutex);
      log.push_back(*msg);
    });
  }

  /// The number of /rosout entries so far (a mark for LogQuery::from).
  std::size_t logSize()
  {
    std::lock_guard<std::mutex> lock(mutex);
    return log.size();
  }

  /// Which /rosout entries countLog counts: from index @p from on, at @p level (-1: any), from the
  /// logger @p name (empty: any; a nodelet logs under its manager's name), containing every text.
  struct LogQuery
  {
    std::size_t from = 0;
    int level = -1;
    std::string name;
    std::vector<std::string> texts;
  };

  /// The recorded /rosout entries that match @p query; the first one's text goes to @p first.
  std::size_t countLog(const LogQuery& query, std::string* first = nullptr)
  {
    std::lock_guard<std::mutex> lock(mutex);
    std::size_t count = 0;
    for (std::size_t i = query.from; i < log.size(); ++i)
    {
      const rosgraph_msgs::Log& entry = log[i];
      if ((query.level >= 0 && entry.level != query.level) || (!query.name.empty() && entry.name != query.name))
        continue;
      bool all = true;
      for (const std::string& text : query.texts)
        all = all && entry.msg.find(text) != std::string::npos;
      if (!all)
        continue;
      if (count++ == 0 && first)
        *first = entry.msg;
    }
    return count;
  }

  void shutdown()
  {
    odometry_sub.shutdown();
    info_sub.shutdown();
    rosout_sub.shutdown();
  }
};

/// The body of a rostest program's main(): the tests run while two threads serve the callbacks.
inline int runTestsWithSpinner(int argc, char** argv, const std::string& node_name)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, node_name);
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return result;
}

}  // namespace test
}  // namespace msd_vo

#endif  // MSD_VO_TEST_ROSTEST_ROSTEST_SUPPORT_H
