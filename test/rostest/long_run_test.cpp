// Long run of the stereo odometry nodelet (issue 6): a looping synthetic sequence of small frames
// (forward, then backward, and so on: the motion stays smooth, the stamps keep increasing) is
// published as fast as the node answers, with at most ~in_flight sets unanswered. The manager's
// memory (VmRSS from /proc, pid from its XML-RPC getPid) is read after the warm-up and at the end;
// the time per frame (~info) is compared between the first and the last window.
//
// The speed of this (virtual) machine itself changes by up to 1.9x for half a minute or more
// (seen with the same program and input, in uninstrumented OpenCV code too), so raw times of two
// windows minutes apart do not tell whether the node slowed down. The yardstick is the node's own
// FAST stage (detect_ms): it does the same work on the same images every loop and keeps no state
// between frames, so its time follows the machine's speed. The slowdown is the growth of
// (total_ms - detect_ms) / detect_ms per frame, for the core, and with wrapper_ms, for the node.
//
// Checks: every set is answered with odometry (nothing dropped), RSS growth from the warm-up to
// the end below ~max_rss_growth_mb, the median of those per-frame ratios in the last window at
// most ~max_slowdown times that in the first, at least ~min_ok_fraction of the frames tracked,
// the pose finite. The raw medians are printed too.
//
// Private parameters (set in the .test file):
//   ~node (string, "/stereo_odometry"), ~stereo (string, "/stereo"),
//   ~manager (string, "/stereo_odometry_manager")
//   ~frames (int, 20000)            stereo sets in all
//   ~width, ~height (int, 320, 240) [px]
//   ~sequence_frames (int, 40)      rendered frames the run loops over
//   ~in_flight (int, 2)             sets published ahead of the answers (<= the node's queue_size)
//   ~warmup_frames (int, 2000)      sets before the first memory reading (~path is full by then)
//   ~window (int, 1000)             sets in the first and last timing window
//   ~max_rss_growth_mb (double, 20) [MB]
//   ~max_slowdown (double, 1.5)
//   ~min_ok_fraction (double, 0.95)

#include "msd_vo/OdometryInfo.h"
#include "msd_vo/dataset/synthetic_sequence.h"

#include "rostest_support.h"

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

namespace
{

constexpr double kFrameStep = 0.1;        // [s] between stamps
constexpr double kAnswerDeadline = 30.0;  // [s] for the node to answer one set

using msd_vo::test::makeCameraInfo;
using msd_vo::test::pidOf;
using msd_vo::test::procStatusKb;
using msd_vo::test::SyntheticFrames;
using msd_vo::test::toImage;

double median(std::vector<double> values)
{
  if (values.empty())
    return std::nan("");
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

struct Answer
{
  bool info = false;
  bool odometry = false;
  bool ok = false;
  double detect_ms = 0.0;      // the core's FAST stage, the machine's yardstick [ms]
  double total_ms = 0.0;       // the core [ms]
  double node_ms = 0.0;        // the core and the wrapper (conversion, tf, publishing) [ms]
  double round_trip_ms = 0.0;  // publishing to ~info, in this process [ms]
};

TEST(LongRun, TwentyThousandFramesWithoutGrowthOrSlowdown)
{
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  const std::string node = pnh.param<std::string>("node", "/stereo_odometry");
  const std::string stereo = pnh.param<std::string>("stereo", "/stereo");
  const std::string manager = pnh.param<std::string>("manager", "/stereo_odometry_manager");
  const int frames = pnh.param("frames", 20000);
  const int width = pnh.param("width", 320);
  const int height = pnh.param("height", 240);
  const int sequence_frames = pnh.param("sequence_frames", 40);
  const int in_flight = std::max(1, pnh.param("in_flight", 2));
  const int warmup = pnh.param("warmup_frames", 2000);
  const int window = pnh.param("window", 1000);
  const double max_rss_growth_mb = pnh.param("max_rss_growth_mb", 20.0);
  const double max_slowdown = pnh.param("max_slowdown", 1.5);
  const double min_ok_fraction = pnh.param("min_ok_fraction", 0.95);
  ASSERT_GT(frames, warmup);
  ASSERT_GE(frames, 2 * window);

  // The camera is the base: no tf warning, the odometry is that of the left camera.
  tf2_ros::StaticTransformBroadcaster static_broadcaster;
  geometry_msgs::TransformStamped mount;
  mount.header.frame_id = "base_link";
  mount.child_frame_id = "camera_left_optical";
  mount.transform.rotation.w = 1.0;
  static_broadcaster.sendTransform(mount);

  // The looping sequence, one message per image, restamped before each publish (roscpp
  // serialises for another process inside publish(), so reusing a message is safe).
  const SyntheticFrames frames_rendered(width, height, sequence_frames);
  const std::string mono8 = sensor_msgs::image_encodings::MONO8;
  std::vector<sensor_msgs::ImagePtr> left(sequence_frames), right(sequence_frames);
  for (std::size_t i = 0; i < left.size(); ++i)
  {
    left[i] = toImage(frames_rendered.left[i], mono8, ros::Time(), "camera_left_optical");
    right[i] = toImage(frames_rendered.right[i], mono8, ros::Time(), "camera_right_optical");
  }
  const msd_vo::StereoCamera& c = frames_rendered.options.camera;
  const sensor_msgs::CameraInfoPtr left_info =
      makeCameraInfo(c, width, height, 0.0, ros::Time(), "camera_left_optical");
  const sensor_msgs::CameraInfoPtr right_info =
      makeCameraInfo(c, width, height, -c.fx * c.baseline, ros::Time(), "camera_right_optical");

  std::mutex mutex;
  std::condition_variable answered_cv;
  std::vector<Answer> answers(static_cast<std::size_t>(frames));
  std::vector<std::chrono::steady_clock::time_point> published(static_cast<std::size_t>(frames));
  int answered = 0;
  int unknown = 0;
  nav_msgs::Odometry last_odometry;
  const ros::Time start(1000.0);
  const auto indexOf = [&](const ros::Time& stamp) {
    return static_cast<long>(std::lround((stamp - start).toSec() / kFrameStep)) - 1;
  };

  ros::Subscriber info_sub =
      nh.subscribe<msd_vo::OdometryInfo>(node + "/info", 1000, [&](const msd_vo::OdometryInfoConstPtr& msg) {
        const auto now = std::chrono::steady_clock::now();
        std::lock_guard<std::mutex> lock(mutex);
        const long k = indexOf(msg->header.stamp);
        if (k < 0 || k >= frames || answers[static_cast<std::size_t>(k)].info)
        {
          ++unknown;
          return;
        }
        Answer& a = answers[static_cast<std::size_t>(k)];
        a.info = true;
        a.ok = msg->ok;
        a.detect_ms = msg->detect_ms;
        a.total_ms = msg->total_ms;
        a.node_ms = msg->total_ms + msg->wrapper_ms;
        a.round_trip_ms =
            std::chrono::duration<double, std::milli>(now - published[static_cast<std::size_t>(k)]).count();
        ++answered;
        answered_cv.notify_all();
      });
  ros::Subscriber odom_sub =
      nh.subscribe<nav_msgs::Odometry>(node + "/odometry", 1000, [&](const nav_msgs::OdometryConstPtr& msg) {
        std::lock_guard<std::mutex> lock(mutex);
        const long k = indexOf(msg->header.stamp);
        if (k >= 0 && k < frames)
          answers[static_cast<std::size_t>(k)].odometry = true;
        last_odometry = *msg;
      });
  ros::Publisher left_pub = nh.advertise<sensor_msgs::Image>(stereo + "/left/image_rect", 10);
  ros::Publisher right_pub = nh.advertise<sensor_msgs::Image>(stereo + "/right/image_rect", 10);
  ros::Publisher left_info_pub = nh.advertise<sensor_msgs::CameraInfo>(stereo + "/left/camera_info", 10);
  ros::Publisher right_info_pub = nh.advertise<sensor_msgs::CameraInfo>(stereo + "/right/camera_info", 10);
  const ros::WallTime connect_end = ros::WallTime::now() + ros::WallDuration(60.0);
  while (ros::ok() && ros::WallTime::now() < connect_end &&
         !(left_pub.getNumSubscribers() > 0 && right_pub.getNumSubscribers() > 0 &&
           left_info_pub.getNumSubscribers() > 0 && right_info_pub.getNumSubscribers() > 0 &&
           info_sub.getNumPublishers() > 0 && odom_sub.getNumPublishers() > 0))
    ros::WallDuration(0.05).sleep();
  ASSERT_GT(left_pub.getNumSubscribers(), 0u) << "the odometry did not subscribe to " << stereo << "/... within 60 s";
  ASSERT_GT(info_sub.getNumPublishers(), 0u);
  ros::WallDuration(0.5).sleep();  // the node's side of the connections
  const int pid = pidOf(manager);
  ASSERT_GT(pid, 0) << "no pid from " << manager << "'s XML-RPC server";

  const auto run_started = std::chrono::steady_clock::now();
  long rss_warm = -1;
  int timeouts = 0;
  const int period = 2 * (sequence_frames - 1);
  for (int k = 0; k < frames && ros::ok(); ++k)
  {
    {
      std::unique_lock<std::mutex> lock(mutex);
      // Bounded pipeline: publish when fewer than in_flight sets are unanswered.
      if (!answered_cv.wait_for(lock, std::chrono::duration<double>(kAnswerDeadline),
                                [&] { return k - answered < in_flight; }))
      {
        ++timeouts;
        ADD_FAILURE() << "no answer within " << kAnswerDeadline << " s; " << answered << " of " << k
                      << " sets answered";
        if (timeouts > 3)
          break;
      }
      if (k == warmup)
        rss_warm = procStatusKb(pid, "VmRSS");
      published[static_cast<std::size_t>(k)] = std::chrono::steady_clock::now();
    }
    const int phase = k % period;
    const std::size_t index = static_cast<std::size_t>(phase < sequence_frames ? phase : period - phase);
    const ros::Time stamp = start + ros::Duration(kFrameStep * (k + 1));
    left[index]->header.stamp = right[index]->header.stamp = stamp;
    left_info->header.stamp = right_info->header.stamp = stamp;
    left_pub.publish(left[index]);
    right_pub.publish(right[index]);
    left_info_pub.publish(left_info);
    right_info_pub.publish(right_info);
  }
  {
    std::unique_lock<std::mutex> lock(mutex);
    answered_cv.wait_for(lock, std::chrono::duration<double>(kAnswerDeadline), [&] { return answered >= frames; });
  }
  ros::WallDuration(0.5).sleep();  // the last odometry
  const double run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_started).count();
  const long rss_end = procStatusKb(pid, "VmRSS");

  std::lock_guard<std::mutex> lock(mutex);
  int with_odometry = 0, ok = 0;
  // Per window: raw times, and the work beyond FAST in units of FAST (see the top of the file).
  struct Window
  {
    std::vector<double> core_ms, node_ms, detect_ms, trip_ms, core_ratio, node_ratio;
  };
  Window first, last;
  for (int k = 0; k < frames; ++k)
  {
    const Answer& a = answers[static_cast<std::size_t>(k)];
    with_odometry += a.odometry;
    ok += a.ok;
    if (!a.info || !(a.detect_ms > 0.0))
      continue;
    Window* w = k < window ? &first : (k >= frames - window ? &last : nullptr);
    if (!w)
      continue;
    w->core_ms.push_back(a.total_ms);
    w->node_ms.push_back(a.node_ms);
    w->detect_ms.push_back(a.detect_ms);
    w->trip_ms.push_back(a.round_trip_ms);
    w->core_ratio.push_back((a.total_ms - a.detect_ms) / a.detect_ms);
    w->node_ratio.push_back((a.node_ms - a.detect_ms) / a.detect_ms);
  }
  const double machine = median(last.detect_ms) / median(first.detect_ms);
  const double core_slowdown = median(last.core_ratio) / median(first.core_ratio);
  const double node_slowdown = median(last.node_ratio) / median(first.node_ratio);
  std::printf("long run: %d sets of %dx%d in %.1f s (%.2f ms per set), %d answered, %d with odometry, %d ok "
              "(%.1f %%), %d unexpected ~info\n",
              frames, width, height, run_seconds, 1e3 * run_seconds / frames, answered, with_odometry, ok,
              100.0 * ok / frames, unknown);
  std::printf("manager %s (pid %d) VmRSS: %ld kB after %d sets, %ld kB at the end (%+.1f MB)\n", manager.c_str(), pid,
              rss_warm, warmup, rss_end, (rss_end - rss_warm) / 1024.0);
  std::printf("median per set, first %d -> last %d sets: core (total_ms) %.3f -> %.3f ms (x%.2f), core + wrapper "
              "%.3f -> %.3f ms (x%.2f), FAST (detect_ms) %.3f -> %.3f ms (x%.2f: the machine), round trip %.2f -> "
              "%.2f ms\n",
              window, window, median(first.core_ms), median(last.core_ms),
              median(last.core_ms) / median(first.core_ms), median(first.node_ms), median(last.node_ms),
              median(last.node_ms) / median(first.node_ms), median(first.detect_ms), median(last.detect_ms), machine,
              median(first.trip_ms), median(last.trip_ms));
  std::printf("slowdown in units of the node's own FAST stage: core x%.2f, core + wrapper x%.2f (bound x%.2f)\n",
              core_slowdown, node_slowdown, max_slowdown);

  EXPECT_EQ(answered, frames) << "sets were dropped";
  EXPECT_EQ(with_odometry, frames) << "sets without odometry";
  EXPECT_EQ(unknown, 0);
  EXPECT_GE(ok, min_ok_fraction * frames) << "too few frames tracked";
  ASSERT_GT(rss_warm, 0);
  ASSERT_GT(rss_end, 0) << "the manager is gone";
  EXPECT_EQ(pidOf(manager), pid) << "the manager restarted";
  EXPECT_LT((rss_end - rss_warm) / 1024.0, max_rss_growth_mb) << "the manager's memory grew";
  ASSERT_FALSE(first.core_ratio.empty() || last.core_ratio.empty()) << "no timing in the first or last window";
  EXPECT_LE(core_slowdown, max_slowdown) << "the core slowed down (time beyond FAST, in units of FAST)";
  EXPECT_LE(node_slowdown, max_slowdown) << "the node (core + wrapper) slowed down (in units of FAST)";
  const geometry_msgs::Point& p = last_odometry.pose.pose.position;
  EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
}

}  // namespace

int main(int argc, char** argv)
{
  return msd_vo::test::runTestsWithSpinner(argc, argv, "long_run_test");
}
