// A lazy image publisher that missed the odometry's subscription (issue 11, Debian 11): nodelet
// 1.10.0 drops the connect callback that image_proc/rectify gets while its onInit runs, so a
// rectifier loaded after the odometry never starts. Here a publisher plays that part: it starts
// publishing an image topic only at the second subscriber connection it hears of, as if the first
// connect callback had been lost. The odometry must notice an input that has a publisher but
// delivers nothing, subscribe again, and then process the frames; an input that delivers is not
// subscribed again.
//
// Private parameters (set in the .test file):
//   ~node (string, "/stereo_odometry")   the odometry under test
//   ~stereo (string, "/stereo")          namespace of the camera topics

#include "rostest_support.h"

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <atomic>
#include <cstddef>
#include <memory>
#include <string>
#include <thread>

namespace
{

using msd_vo::test::OutputRecorder;
using msd_vo::test::StereoPublishers;
using msd_vo::test::SyntheticFrames;
using msd_vo::test::toImage;
using msd_vo::test::waitFor;

constexpr int kWidth = 480;
constexpr int kHeight = 200;
constexpr int kFrames = 20;
constexpr double kFramePeriod = 0.1;  // [s] 10 Hz, as the synthetic drive

/// The stereo driver with lazy image topics: each image topic is published only from its second
/// subscriber connection on (the first connect callback is "lost"); camera_info always.
class LazyStereoDriver
{
public:
  explicit LazyStereoDriver(const std::string& stereo) : frames_(kWidth, kHeight, kFrames)
  {
    ros::NodeHandle nh;
    publishers_.advertise(nh, stereo, 10, countConnect(left_connects_), countConnect(right_connects_));
    thread_ = std::thread([this] { run(); });
  }

  ~LazyStereoDriver()
  {
    done_ = true;
    thread_.join();
  }

  int leftConnects() const { return left_connects_; }
  int rightConnects() const { return right_connects_; }
  int published() const { return published_; }

private:
  static ros::SubscriberStatusCallback countConnect(std::atomic<int>& connects)
  {
    return [&connects](const ros::SingleSubscriberPublisher&) { ++connects; };
  }

  void run()
  {
    ros::Time stamp = ros::Time::now();
    std::size_t i = 0;
    while (!done_ && ros::ok())
    {
      ros::WallDuration(kFramePeriod).sleep();
      stamp += ros::Duration(kFramePeriod);
      const bool left_started = left_connects_ >= 2;
      const bool right_started = right_connects_ >= 2;
      const msd_vo::StereoCamera& c = frames_.options.camera;
      publishers_.publishInfo(c, kWidth, kHeight, c.baseline, stamp);
      if (left_started)
        publishers_.left.publish(
            toImage(frames_.left[i], sensor_msgs::image_encodings::MONO8, stamp, "camera_left_optical"));
      if (right_started)
        publishers_.right.publish(
            toImage(frames_.right[i], sensor_msgs::image_encodings::MONO8, stamp, "camera_right_optical"));
      if (left_started && right_started)
      {
        ++published_;
        i = (i + 1) % frames_.left.size();
      }
    }
  }

  SyntheticFrames frames_;
  StereoPublishers publishers_;
  std::atomic<int> left_connects_{ 0 };
  std::atomic<int> right_connects_{ 0 };
  std::atomic<int> published_{ 0 };
  std::atomic<bool> done_{ false };
  std::thread thread_;
};

TEST(LazyInput, APublisherThatMissedTheSubscriptionIsSubscribedAgainAndTheFramesAreProcessed)
{
  ros::NodeHandle pnh("~");
  const std::string node = pnh.param<std::string>("node", "/stereo_odometry");
  const std::string stereo = pnh.param<std::string>("stereo", "/stereo");
  ros::NodeHandle nh;
  OutputRecorder recorder;
  recorder.subscribe(nh, node, 1000);
  LazyStereoDriver driver(stereo);

  // The odometry subscribes (the first connection, "lost"), finds both inputs silent with the same
  // publisher for 6 s (three of its 2 s checks), and subscribes again: the driver starts.
  EXPECT_TRUE(waitFor([&] { return driver.leftConnects() >= 2 && driver.rightConnects() >= 2; }))
      << "connections heard: left " << driver.leftConnects() << ", right " << driver.rightConnects();
  EXPECT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(recorder.mutex);
    return recorder.odometry.size() >= 10;
  })) << "odometry messages: "
      << recorder.odometry.size() << " for " << driver.published() << " stereo sets published";
  EXPECT_TRUE(waitFor([&] { return recorder.countLog({ 0, -1, "", { "subscribing again" } }) >= 2; }))
      << "the odometry did not say that it subscribed again";

  // Both inputs deliver now: no further subscription, no further message.
  const int left = driver.leftConnects();
  const int right = driver.rightConnects();
  ros::WallDuration(8.0).sleep();  // more than the odometry's 6 s of silence
  EXPECT_EQ(driver.leftConnects(), left);
  EXPECT_EQ(driver.rightConnects(), right);
  EXPECT_EQ(recorder.countLog({ 0, -1, "", { "subscribing again" } }), 2U);
  recorder.shutdown();
}

}  // namespace

int main(int argc, char** argv)
{
  return msd_vo::test::runTestsWithSpinner(argc, argv, "lazy_input_test");
}
