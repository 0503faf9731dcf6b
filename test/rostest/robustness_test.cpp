// Robustness test of the stereo odometry nodelet (issue 6). Between good synthetic frames the test
// publishes crafted stereo sets -- bad images, bad camera_info, broken streams -- and checks for
// each case the result the node defines, each step with an explicit deadline:
//   - rejected input: no odometry for the set, ~info with status "invalid_input" and the reason,
//     an ERROR or WARN from the manager on /rosout naming the problem (and the topic, where the
//     node names one);
//   - lost tracking (images without usable texture): odometry flagged (~info not ok) with a large
//     covariance, the pose on the constant-velocity extrapolation of the last good motion;
//   - afterwards good frames again: odometry for each, tracking ok within a few frames;
//   - the manager keeps running (the same pid from the first test to the last), and a burst of
//     frames faster than the node processes them does not make its memory grow.
// The node throttles repeated per-frame messages to one per 5 s per call site, so a case keeps
// publishing its bad sets until the message arrives (at most kLogDeadline).
//
// Private parameters (set in the .test file):
//   ~node (string, "/stereo_odometry")              namespace of the odometry's outputs and services
//   ~stereo (string, "/stereo")                     namespace of the camera topics
//   ~manager (string, "/stereo_odometry_manager")   the nodelet manager: its pid, its name on /rosout
//   ~burst_frames (int, 200)                        sets published as fast as possible in the burst
//   ~burst_memory_bound_mb (double, 40) [MB]        allowed peak VmRSS growth of the manager in the burst
// The node's sync_check_period and odometry/failure_variance are read from its private namespace.

#include "msd_vo/OdometryInfo.h"
#include "msd_vo/dataset/synthetic_sequence.h"

#include "rostest_support.h"

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Empty.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace
{

namespace enc = sensor_msgs::image_encodings;
using msd_vo::test::kDeadline;  // for the node to answer a set on ~info
using msd_vo::test::makeCameraInfo;
using msd_vo::test::pidOf;
using msd_vo::test::procStatusKb;
using msd_vo::test::SyntheticFrames;
using msd_vo::test::toEigen;
using msd_vo::test::toImage;
using msd_vo::test::waitFor;

constexpr double kLogDeadline = 8.0;  // [s] of bad sets until the throttled message shows (throttle: 5 s)
constexpr double kSilence = 1.0;      // [s] to wait when nothing must come back
constexpr double kFrameStep = 0.1;    // [s] between stamps (10 Hz, as the synthetic drive)
constexpr int kWidth = 480;
constexpr int kHeight = 200;
constexpr int kFrames = 48;            // rendered; published forward, then backward, and so on
constexpr int kMaxRecoveryFrames = 4;  // good sets after a fault until tracking must be ok again

double angleOf(const Eigen::Isometry3d& T)
{
  return Eigen::AngleAxisd(T.linear()).angle();
}

/// Rendered once for all tests.
SyntheticFrames& sequence()
{
  static SyntheticFrames s(kWidth, kHeight, kFrames);
  return s;
}

/// One stereo set as it goes on the wire; a null pointer is not published.
struct StereoSet
{
  sensor_msgs::ImagePtr left;
  sensor_msgs::ImagePtr right;
  sensor_msgs::CameraInfoPtr left_info;
  sensor_msgs::CameraInfoPtr right_info;

  /// Replaces both images by @p l and @p r (mono8 unless told), the camera_info sizes follow.
  void setImages(const cv::Mat& l, const cv::Mat& r, const std::string& encoding = enc::MONO8)
  {
    left = toImage(l, encoding, left->header.stamp, left->header.frame_id);
    right = toImage(r, encoding, right->header.stamp, right->header.frame_id);
    left_info->width = right_info->width = static_cast<unsigned>(l.cols);
    left_info->height = right_info->height = static_cast<unsigned>(l.rows);
  }
};

using Spoil = std::function<void(StereoSet&)>;

class RobustnessTest : public testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    ros::NodeHandle pnh("~");
    pnh.param<std::string>("node", node_, "/stereo_odometry");
    pnh.param<std::string>("stereo", stereo_, "/stereo");
    pnh.param<std::string>("manager", manager_, "/stereo_odometry_manager");
    // The node's own values (its private parameters, from the launch file and the YAML), so that
    // the test cannot disagree with the node; the defaults are the node's defaults.
    ros::param::param(node_ + "/sync_check_period", sync_check_period_, 15.0);
    ros::param::param(node_ + "/odometry/failure_variance", failure_variance_, 1000.0);
    pnh.param("burst_frames", burst_frames_, 200);
    pnh.param("burst_memory_bound_mb", burst_memory_bound_mb_, 40.0);

    // The camera is the base: the odometry is that of the left camera's optical frame.
    geometry_msgs::TransformStamped mount;
    mount.header.frame_id = "base_link";
    mount.child_frame_id = "camera_left_optical";
    mount.transform.rotation.w = 1.0;
    static_broadcaster_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
    static_broadcaster_->sendTransform(mount);
    sequence();  // render before the clock of any deadline starts
  }

  static void TearDownTestSuite()
  {
    static_broadcaster_.reset();
  }

  void SetUp() override
  {
    ros::NodeHandle nh;
    // Large queues: the burst test must hand every set to the node's connection, whose own
    // (queue_size) queues are what is under test.
    stereo_pubs_.advertise(nh, stereo_, 1000);
    outputs_.subscribe(nh, node_, 1000);
    ASSERT_TRUE(waitFor(
        [this] {
          return stereo_pubs_.connected() && outputs_.odometry_sub.getNumPublishers() > 0 &&
                 outputs_.info_sub.getNumPublishers() > 0 &&
                 outputs_.rosout_sub.getNumPublishers() >= 2;
        },
        60.0))
        << "the odometry did not connect to " << stereo_ << "/... and " << node_ << "/... within 60 s";
    ros::WallDuration(0.2).sleep();  // the node's side of the connections
    if (pid_ < 0)
    {
      pid_ = pidOf(manager_);
      ASSERT_GT(pid_, 0) << "no pid from " << manager_ << "'s XML-RPC server";
    }
  }

  void TearDown() override
  {
    outputs_.shutdown();
  }

  /// Sequence frame @p index at @p stamp, as a well-behaved driver publishes it.
  static StereoSet goodSet(int index, const ros::Time& stamp)
  {
    const SyntheticFrames& seq = sequence();
    const msd_vo::StereoCamera& c = seq.options.camera;
    StereoSet set;
    set.left = toImage(seq.left[static_cast<std::size_t>(index)], enc::MONO8, stamp, "camera_left_optical");
    set.right = toImage(seq.right[static_cast<std::size_t>(index)], enc::MONO8, stamp, "camera_right_optical");
    set.left_info = makeCameraInfo(c, kWidth, kHeight, 0.0, stamp, "camera_left_optical");
    set.right_info = makeCameraInfo(c, kWidth, kHeight, -c.fx * c.baseline, stamp, "camera_right_optical");
    return set;
  }

  void publish(const StereoSet& set)
  {
    if (set.left)
      stereo_pubs_.left.publish(set.left);
    if (set.right)
      stereo_pubs_.right.publish(set.right);
    if (set.left_info)
      stereo_pubs_.left_info.publish(set.left_info);
    if (set.right_info)
      stereo_pubs_.right_info.publish(set.right_info);
  }

  /// Index of the next frame: forward through the sequence, then backwards, and so on.
  static int nextIndex()
  {
    const int period = 2 * (kFrames - 1);
    const int phase = step_ % period;
    ++step_;
    return phase < kFrames ? phase : period - phase;
  }

  static int indexAt(int step)
  {
    const int period = 2 * (kFrames - 1);
    const int phase = step % period;
    return phase < kFrames ? phase : period - phase;
  }

  /// Publishes the next frame (spoilt by @p spoil) 0.1 s after the last; with @p answered, waits
  /// until the node answers it on ~info (lock-step: nothing is dropped however slow the machine).
  ros::Time step(const Spoil& spoil = Spoil(), bool answered = true, double deadline = kDeadline)
  {
    stamp_ += ros::Duration(kFrameStep);
    last_index_ = nextIndex();
    StereoSet set = goodSet(last_index_, stamp_);
    if (spoil)
      spoil(set);
    publish(set);
    if (answered)
    {
      EXPECT_TRUE(waitForInfo(stamp_, deadline))
          << "no ~info for the set at " << stamp_ << " within " << deadline << " s";
    }
    return stamp_;
  }

  std::vector<msd_vo::OdometryInfo> infosAt(const ros::Time& stamp)
  {
    std::lock_guard<std::mutex> lock(outputs_.mutex);
    std::vector<msd_vo::OdometryInfo> out;
    for (const msd_vo::OdometryInfo& info : outputs_.info)
    {
      if (info.header.stamp == stamp)
        out.push_back(info);
    }
    return out;
  }

  /// The first ~info of @p stamp; when none came, one with status "(no ~info)" and ok false, so
  /// that a missing answer fails the checks that follow instead of crashing the program.
  msd_vo::OdometryInfo infoAt(const ros::Time& stamp)
  {
    const std::vector<msd_vo::OdometryInfo> infos = infosAt(stamp);
    if (!infos.empty())
      return infos.front();
    msd_vo::OdometryInfo missing;
    missing.header.stamp = stamp;
    missing.status = "(no ~info)";
    missing.reason = "no ~info was received for this stamp";
    missing.ok = false;
    return missing;
  }

  std::vector<nav_msgs::Odometry> odometryAt(const ros::Time& stamp)
  {
    std::lock_guard<std::mutex> lock(outputs_.mutex);
    std::vector<nav_msgs::Odometry> out;
    for (const nav_msgs::Odometry& o : outputs_.odometry)
    {
      if (o.header.stamp == stamp)
        out.push_back(o);
    }
    return out;
  }

  bool waitForInfo(const ros::Time& stamp, double seconds = kDeadline)
  {
    return waitFor([&] { return !infosAt(stamp).empty(); }, seconds);
  }

  /// The odometry of @p stamp; waits for it (it is published just before ~info).
  bool waitForOdometry(const ros::Time& stamp, nav_msgs::Odometry& out, double seconds = 2.0)
  {
    const bool arrived = waitFor([&] { return !odometryAt(stamp).empty(); }, seconds);
    if (arrived)
      out = odometryAt(stamp).front();
    return arrived;
  }

  /// The first /rosout entry after @p mark from the manager at @p level containing every text.
  bool findLog(std::size_t mark, std::uint8_t level, const std::vector<std::string>& texts,
               std::string* found = nullptr)
  {
    return outputs_.countLog({ mark, level, manager_, texts }, found) > 0;
  }

  std::size_t countLog(std::size_t mark, std::uint8_t level, const std::string& text)
  {
    return outputs_.countLog({ mark, level, manager_, { text } });
  }

  /// Good sets until one is tracked (status ok), then @p more; fails the test when tracking does
  /// not resume within kMaxRecoveryFrames sets or a set gets no odometry. Returns the last stamp.
  ros::Time recover(int more = 0, const char* after = "the fault")
  {
    int frames = 0;
    bool ok = false;
    while (frames < kMaxRecoveryFrames + 2 && !ok)
    {
      const ros::Time t = step();
      ++frames;
      nav_msgs::Odometry odometry;
      EXPECT_TRUE(waitForOdometry(t, odometry)) << "no odometry for a good set after " << after;
      const std::vector<msd_vo::OdometryInfo> infos = infosAt(t);
      ok = !infos.empty() && infos.front().ok;
    }
    EXPECT_TRUE(ok) << "tracking did not resume within " << frames << " good sets after " << after;
    EXPECT_LE(frames, kMaxRecoveryFrames) << "tracking resumed only after " << frames << " good sets after " << after;
    for (int i = 0; i < more; ++i)
      step();
    return stamp_;
  }

  /// Publishes spoilt sets, at least @p min_sets, until the manager logs @p texts at @p level
  /// (throttled messages: at most kLogDeadline). Returns their stamps.
  std::vector<ros::Time> publishUntilLogged(const Spoil& spoil, std::size_t min_sets, std::uint8_t level,
                                            const std::vector<std::string>& texts, bool answered = true)
  {
    const std::size_t mark = outputs_.logSize();
    std::vector<ros::Time> stamps;
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(kLogDeadline);
    while (ros::ok())
    {
      stamps.push_back(step(spoil, answered));
      if (stamps.size() >= min_sets && findLog(mark, level, texts))
        break;
      if (ros::WallTime::now() > end)
        break;
      ros::WallDuration(0.2).sleep();
    }
    std::string message;
    EXPECT_TRUE(waitFor([&] { return findLog(mark, level, texts, &message); }, 2.0))
        << "no " << (level == rosgraph_msgs::Log::ERROR ? "ERROR" : "WARN") << " from " << manager_
        << " on /rosout containing '" << texts.front() << "'"
        << (texts.size() > 1 ? " and '" + texts.back() + "'" : "");
    std::printf("  %zu sets; /rosout: %s\n", stamps.size(), message.c_str());
    return stamps;
  }

  /// A fault that the node rejects before tracking: ~info invalid_input with @p reason, no odometry,
  /// the message on /rosout, then recovery.
  void expectRejected(const Spoil& spoil, const std::string& reason, std::uint8_t level,
                      const std::vector<std::string>& log_texts)
  {
    recover(1, "the previous test");
    const std::vector<ros::Time> stamps = publishUntilLogged(spoil, 3, level, log_texts);
    for (const ros::Time& t : stamps)
    {
      const std::vector<msd_vo::OdometryInfo> infos = infosAt(t);
      ASSERT_FALSE(infos.empty());
      EXPECT_EQ(infos.front().status, "invalid_input") << "at " << t;
      EXPECT_FALSE(infos.front().ok);
      EXPECT_NE(infos.front().reason.find(reason), std::string::npos)
          << "~info reason '" << infos.front().reason << "' does not contain '" << reason << "'";
      EXPECT_TRUE(odometryAt(t).empty()) << "odometry was published for a rejected set at " << t;
    }
    if (!stamps.empty())
    {
      const msd_vo::OdometryInfo last = infoAt(stamps.back());
      std::printf("  ~info: %s: %s\n", last.status.c_str(), last.reason.c_str());
    }
    recover(0, "rejected sets");
  }

  /// A fault that makes tracking fail: odometry for every set, flagged, with a large covariance,
  /// the pose on the constant-velocity extrapolation; then recovery.
  void expectLost(const Spoil& spoil, const std::vector<std::string>& statuses)
  {
    // The last set tracked, the one before it answered: the core's last good motion is known.
    recover(0, "the previous test");
    for (int i = 0; i < kMaxRecoveryFrames && !infoAt(step()).ok; ++i)
    {}
    nav_msgs::Odometry before, last_good;
    const ros::Time t_last = stamp_;
    ASSERT_TRUE(waitForOdometry(t_last - ros::Duration(kFrameStep), before));
    ASSERT_TRUE(waitForOdometry(t_last, last_good));
    ASSERT_TRUE(infoAt(t_last).ok);
    // The core extrapolates with its last good frame-to-frame motion, at equal time steps unchanged.
    const Eigen::Isometry3d motion = toEigen(before.pose.pose).inverse() * toEigen(last_good.pose.pose);
    Eigen::Isometry3d expected = toEigen(last_good.pose.pose);

    const std::vector<ros::Time> stamps =
        publishUntilLogged(spoil, 3, rosgraph_msgs::Log::WARN, { "tracking failed", "constant-velocity" });
    double largest_deviation = 0.0;
    for (const ros::Time& t : stamps)
    {
      expected = expected * motion;
      const std::vector<msd_vo::OdometryInfo> infos = infosAt(t);
      ASSERT_FALSE(infos.empty());
      const msd_vo::OdometryInfo& info = infos.front();
      EXPECT_FALSE(info.ok) << "a set without usable texture was tracked at " << t;
      EXPECT_NE(std::find(statuses.begin(), statuses.end(), info.status), statuses.end())
          << "unexpected status " << info.status << " (" << info.reason << ")";
      nav_msgs::Odometry odometry;
      ASSERT_TRUE(waitForOdometry(t, odometry)) << "lost tracking must still publish odometry (flagged)";
      for (int i : { 0, 7, 14, 21, 28, 35 })
      {
        EXPECT_GE(odometry.pose.covariance[static_cast<std::size_t>(i)], 0.5 * failure_variance_)
            << "pose covariance diagonal " << i / 7 << " is not large while tracking is lost";
        EXPECT_TRUE(std::isfinite(odometry.pose.covariance[static_cast<std::size_t>(i)]));
      }
      const Eigen::Isometry3d pose = toEigen(odometry.pose.pose);
      const double deviation = (pose.translation() - expected.translation()).norm();
      largest_deviation = std::max(largest_deviation, deviation);
      EXPECT_LT(deviation, 1e-3) << "the pose left the constant-velocity extrapolation at " << t;
      EXPECT_LT(angleOf(pose.inverse() * expected), 1e-4);
    }
    const msd_vo::OdometryInfo last = infoAt(stamps.back());
    std::printf("  ~info: %s: %s; pose within %.2g m of the extrapolation\n", last.status.c_str(),
                last.reason.c_str(), largest_deviation);
    recover(0, "lost tracking");
  }

  /// Starts the sequence again at frame 0 with the pose reset: the odometry is then the ground truth.
  void restartSequence()
  {
    std_srvs::Empty reset;
    ASSERT_TRUE(ros::service::waitForService(node_ + "/reset_pose", ros::Duration(kDeadline)));
    ASSERT_TRUE(ros::service::call(node_ + "/reset_pose", reset));
    step_ = 0;
  }

  static cv::Mat upscaled(const cv::Mat& image, cv::Size size)
  {
    cv::Mat out;
    cv::resize(image, out, size, 0, 0, cv::INTER_LINEAR);
    return out;
  }

  /// The camera of the sequence for images resized to @p size.
  static msd_vo::StereoCamera scaledCamera(cv::Size size)
  {
    msd_vo::StereoCamera c = sequence().options.camera;
    const double sx = static_cast<double>(size.width) / kWidth;
    const double sy = static_cast<double>(size.height) / kHeight;
    c.fx *= sx;
    c.cx = (c.cx + 0.5) * sx - 0.5;
    c.fy *= sy;
    c.cy = (c.cy + 0.5) * sy - 0.5;
    return c;
  }

  static std::string node_;
  static std::string stereo_;
  static std::string manager_;
  static double sync_check_period_;
  static double failure_variance_;
  static int burst_frames_;
  static double burst_memory_bound_mb_;
  static int pid_;
  static ros::Time stamp_;
  static int step_;
  static int last_index_;
  static std::unique_ptr<tf2_ros::StaticTransformBroadcaster> static_broadcaster_;

  msd_vo::test::StereoPublishers stereo_pubs_;
  msd_vo::test::OutputRecorder outputs_;
};

std::string RobustnessTest::node_;
std::string RobustnessTest::stereo_;
std::string RobustnessTest::manager_;
double RobustnessTest::sync_check_period_ = 15.0;
double RobustnessTest::failure_variance_ = 1000.0;
int RobustnessTest::burst_frames_ = 200;
double RobustnessTest::burst_memory_bound_mb_ = 40.0;
int RobustnessTest::pid_ = -1;
ros::Time RobustnessTest::stamp_(2000.0);
int RobustnessTest::step_ = 0;
int RobustnessTest::last_index_ = 0;
std::unique_ptr<tf2_ros::StaticTransformBroadcaster> RobustnessTest::static_broadcaster_;

// ---------------------------------------------------------------------------------------------
// The baseline: good sets are tracked. Runs first.

TEST_F(RobustnessTest, GoodFramesAreTracked)
{
  const ros::Time first = step();
  EXPECT_EQ(infoAt(first).status, "first_frame");
  recover(3, "the first frame");
  std::printf("manager %s: pid %d, VmRSS %ld kB\n", manager_.c_str(), pid_, procStatusKb(pid_, "VmRSS"));
}

// ---------------------------------------------------------------------------------------------
// Images

TEST_F(RobustnessTest, EmptyImageIsRejected)
{
  expectRejected([](StereoSet& s) { s.setImages(cv::Mat(), cv::Mat()); }, "image is empty", rosgraph_msgs::Log::ERROR,
                 { "image is empty", stereo_ + "/left/image_rect" });
}

TEST_F(RobustnessTest, OnePixelImageIsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        s.setImages(cv::Mat(1, 1, CV_8UC1, cv::Scalar(128)), cv::Mat(1, 1, CV_8UC1, cv::Scalar(128)));
      },
      "too small", rosgraph_msgs::Log::WARN, { "rejected", "too small" });
}

TEST_F(RobustnessTest, ImageSizeMismatchIsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        const SyntheticFrames& seq = sequence();
        s.right = toImage(seq.right[0](cv::Rect(0, 0, kWidth - 16, kHeight)).clone(), enc::MONO8, s.right->header.stamp,
                          s.right->header.frame_id);
      },
      "differ in size", rosgraph_msgs::Log::ERROR, { "differ in size", stereo_ + "/right/image_rect" });
}

TEST_F(RobustnessTest, EncodingYuv422IsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        const cv::Mat grey = sequence().left[0];
        cv::Mat yuv;
        cv::merge(std::vector<cv::Mat>{ grey, cv::Mat(grey.size(), CV_8UC1, cv::Scalar(128)) }, yuv);
        s.left = toImage(yuv, enc::YUV422, s.left->header.stamp, s.left->header.frame_id);
      },
      "'yuv422' is not supported", rosgraph_msgs::Log::ERROR,
      { "'yuv422' is not supported", stereo_ + "/left/image_rect" });
}

TEST_F(RobustnessTest, ImageSmallerThanTheDescriptorPatchIsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        s.setImages(sequence().left[0](cv::Rect(0, 0, 20, 20)).clone(),
                    sequence().right[0](cv::Rect(0, 0, 20, 20)).clone());
      },
      "too small", rosgraph_msgs::Log::WARN, { "rejected", "20x20 px are too small" });
}

TEST_F(RobustnessTest, Encoding32FC1IsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        cv::Mat as_float;
        sequence().right[0].convertTo(as_float, CV_32F);
        s.right = toImage(as_float, enc::TYPE_32FC1, s.right->header.stamp, s.right->header.frame_id);
      },
      "'32FC1' is not supported", rosgraph_msgs::Log::ERROR,
      { "'32FC1' is not supported", stereo_ + "/right/image_rect" });
}

TEST_F(RobustnessTest, AllBlackImagesLoseTracking)
{
  expectLost(
      [](StereoSet& s) {
        s.setImages(cv::Mat::zeros(kHeight, kWidth, CV_8UC1), cv::Mat::zeros(kHeight, kWidth, CV_8UC1));
      },
      { "too_few_corners" });
}

TEST_F(RobustnessTest, Encoding8UC3WithoutColourOrderIsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        cv::Mat colour;
        cv::cvtColor(sequence().left[0], colour, cv::COLOR_GRAY2BGR);
        s.left = toImage(colour, enc::TYPE_8UC3, s.left->header.stamp, s.left->header.frame_id);
      },
      "'8UC3' is not supported", rosgraph_msgs::Log::ERROR, { "'8UC3' is not supported" });
}

TEST_F(RobustnessTest, AllWhiteImagesLoseTracking)
{
  expectLost(
      [](StereoSet& s) {
        s.setImages(cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(255)),
                    cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(255)));
      },
      { "too_few_corners" });
}

TEST_F(RobustnessTest, MalformedImageDataIsRejected)
{
  // data shorter than height * step: a broken driver or bag; cv_bridge refuses it (not read past its end)
  expectRejected([](StereoSet& s) { s.left->data.resize(s.left->data.size() / 2); }, "could not convert",
                 rosgraph_msgs::Log::ERROR, { "could not convert the 'mono8' image", stereo_ + "/left/image_rect" });
}

TEST_F(RobustnessTest, PureNoiseLosesTracking)
{
  int seed = 0;
  expectLost(
      [&seed](StereoSet& s) {
        cv::Mat l(kHeight, kWidth, CV_8UC1), r(kHeight, kWidth, CV_8UC1);
        cv::RNG rng(static_cast<std::uint64_t>(++seed));
        rng.fill(l, cv::RNG::UNIFORM, 0, 256);
        rng.fill(r, cv::RNG::UNIFORM, 0, 256);
        s.setImages(l, r);
      },
      { "too_few_matches", "ransac_failed", "not_converged", "too_few_corners" });
}

TEST_F(RobustnessTest, UnrectifiedPairLosesTracking)
{
  // The right image 30 px lower than the left: far outside the row tolerance of stereo matching.
  expectLost(
      [](StereoSet& s) {
        const cv::Mat& r = sequence().right[static_cast<std::size_t>(last_index_)];
        cv::Mat shifted(r.size(), CV_8UC1, cv::Scalar(0));
        r(cv::Rect(0, 0, kWidth, kHeight - 30)).copyTo(shifted(cv::Rect(0, 30, kWidth, kHeight - 30)));
        s.setImages(sequence().left[static_cast<std::size_t>(last_index_)], shifted);
      },
      { "too_few_matches", "ransac_failed", "not_converged" });
}

// ---------------------------------------------------------------------------------------------
// camera_info

TEST_F(RobustnessTest, CameraInfoAllZeroIsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        s.left_info = boost::make_shared<sensor_msgs::CameraInfo>();
        s.left_info->header = s.left->header;
        s.right_info = boost::make_shared<sensor_msgs::CameraInfo>();
        s.right_info->header = s.right->header;
      },
      "P is all zero", rosgraph_msgs::Log::ERROR, { "P is all zero", stereo_ + "/left/camera_info" });
}

TEST_F(RobustnessTest, NegativeBaselineIsRejected)
{
  expectRejected([](StereoSet& s) { s.right_info->P[3] = -s.right_info->P[3]; }, "baseline of -0.537",
                 rosgraph_msgs::Log::ERROR, { "baseline of -0.537", stereo_ + "/right/camera_info" });
}

TEST_F(RobustnessTest, CameraInfoSizeMismatchIsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        s.left_info->width = s.right_info->width = 1241;
        s.left_info->height = s.right_info->height = 376;
      },
      "camera_info is for 1241x376 px images", rosgraph_msgs::Log::ERROR,
      { "camera_info is for 1241x376 px images but the left image is 480x200 px", stereo_ + "/left/camera_info" });
}

TEST_F(RobustnessTest, ZeroBaselineIsRejected)
{
  expectRejected([](StereoSet& s) { s.right_info->P[3] = 0.0; }, "gives a baseline of", rosgraph_msgs::Log::ERROR,
                 { "P[3] = 0 gives a baseline", stereo_ + "/right/camera_info" });
}

TEST_F(RobustnessTest, NanBaselineIsRejected)
{
  expectRejected([](StereoSet& s) { s.right_info->P[3] = std::numeric_limits<double>::quiet_NaN(); }, "NaN",
                 rosgraph_msgs::Log::ERROR, { "right camera_info: P contains a NaN" });
}

TEST_F(RobustnessTest, FocalLengthZeroIsRejected)
{
  expectRejected(
      [](StereoSet& s) {
        for (auto& info : { s.left_info, s.right_info })
        {
          info->K[0] = 0.0;
          info->P[0] = 0.0;
        }
      },
      "fx = 0", rosgraph_msgs::Log::ERROR, { "P[0] (fx = 0)", stereo_ + "/left/camera_info" });
}

TEST_F(RobustnessTest, ZeroKWithValidPIsTracked)
{
  recover(1, "the previous test");
  int ok = 0;
  for (int i = 0; i < 4; ++i)
  {
    const ros::Time t = step([](StereoSet& s) {
      s.left_info->K.fill(0.0);
      s.right_info->K.fill(0.0);
      s.left_info->R.fill(0.0);
      s.right_info->R.fill(0.0);
    });
    nav_msgs::Odometry odometry;
    EXPECT_TRUE(waitForOdometry(t, odometry)) << "K = 0 with a valid P must be used (P is the calibration)";
    ok += infoAt(t).ok;
  }
  EXPECT_GE(ok, 3) << "K = 0 with a valid P: tracking must go on";
}

TEST_F(RobustnessTest, DistortionWarnsOnceAndIsTracked)
{
  recover(1, "the previous test");
  const std::size_t mark = outputs_.logSize();
  int ok = 0;
  for (int i = 0; i < 5; ++i)
  {
    const ros::Time t = step([](StereoSet& s) {
      s.left_info->D = { -0.17, 0.02, 0.0, 0.0, 0.0 };
      s.right_info->D = { -0.17, 0.02, 0.0, 0.0, 0.0 };
    });
    nav_msgs::Odometry odometry;
    EXPECT_TRUE(waitForOdometry(t, odometry)) << "non-zero D only warns: the images are taken as rectified";
    ok += infoAt(t).ok;
  }
  EXPECT_GE(ok, 4);
  EXPECT_TRUE(waitFor([&] { return countLog(mark, rosgraph_msgs::Log::WARN, "non-zero distortion") > 0; }, 2.0)) << "no"
                                                                                                                    " w"
                                                                                                                    "ar"
                                                                                                                    "ni"
                                                                                                                    "ng"
                                                                                                                    " a"
                                                                                                                    "bo"
                                                                                                                    "ut"
                                                                                                                    " n"
                                                                                                                    "on"
                                                                                                                    "-z"
                                                                                                                    "er"
                                                                                                                    "o "
                                                                                                                    "di"
                                                                                                                    "st"
                                                                                                                    "or"
                                                                                                                    "ti"
                                                                                                                    "on"
                                                                                                                    " c"
                                                                                                                    "oe"
                                                                                                                    "ff"
                                                                                                                    "ic"
                                                                                                                    "ie"
                                                                                                                    "nt"
                                                                                                                    "s";
  ros::WallDuration(0.3).sleep();
  EXPECT_EQ(countLog(mark, rosgraph_msgs::Log::WARN, "non-zero distortion"), 1u) << "warned more than once";
}

TEST_F(RobustnessTest, DistortionOfTheWrongLengthIsRejected)
{
  expectRejected([](StereoSet& s) { s.left_info->D = { -0.17, 0.02, 0.0, 0.0 }; }, "D has 4 coefficients",
                 rosgraph_msgs::Log::ERROR,
                 { "D has 4 coefficients, but distortion_model 'plumb_bob' needs 5", stereo_ + "/left/camera_info" });
}

TEST_F(RobustnessTest, RectificationThatIsNoRotationIsRejected)
{
  expectRejected([](StereoSet& s) { s.right_info->R = { 1.0, 0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 }; },
                 "R is not a rotation", rosgraph_msgs::Log::ERROR,
                 { "R is not a rotation", stereo_ + "/right/camera_info" });
}

// ---------------------------------------------------------------------------------------------
// Streams

TEST_F(RobustnessTest, DuplicateStampIsRejected)
{
  recover(1, "the previous test");
  const std::size_t mark = outputs_.logSize();
  std::vector<ros::Time> duplicated;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(kLogDeadline);
  while (ros::ok() && (duplicated.size() < 2 || !findLog(mark, rosgraph_msgs::Log::WARN, { "repeats" })) &&
         ros::WallTime::now() < end)
  {
    const ros::Time t = step();
    // The next frame's images with the same stamp (a driver that stamps with a stale clock).
    StereoSet again = goodSet(nextIndex(), t);
    publish(again);
    ASSERT_TRUE(waitFor([&] { return infosAt(t).size() >= 2; })) << "the set with a repeated stamp was not answered";
    duplicated.push_back(t);
    ros::WallDuration(0.2).sleep();
  }
  EXPECT_TRUE(waitFor(
      [&] {
        return findLog(mark, rosgraph_msgs::Log::WARN, { "rejected", "repeats" });
      },
      2.0))
      << "no warning about the repeated stamp";
  for (const ros::Time& t : duplicated)
  {
    const std::vector<msd_vo::OdometryInfo> infos = infosAt(t);
    ASSERT_EQ(infos.size(), 2u);
    EXPECT_EQ(infos[1].status, "invalid_input");
    EXPECT_NE(infos[1].reason.find("repeats the previous frame"), std::string::npos) << infos[1].reason;
    EXPECT_EQ(odometryAt(t).size(), 1u) << "one odometry message per stamp";
  }
  std::printf("  %zu duplicated stamps; ~info: %s\n", duplicated.size(), infosAt(duplicated.back())[1].reason.c_str());
  recover(0, "duplicated stamps");
}

TEST_F(RobustnessTest, GapOfSecondsKeepsThePoseSane)
{
  recover(2, "the previous test");
  nav_msgs::Odometry before;
  ASSERT_TRUE(waitForOdometry(stamp_, before));
  const int index_before = last_index_;
  stamp_ += ros::Duration(5.0);  // the driver stalled for 5 s; the images continue where they were
  const ros::Time t = step();
  nav_msgs::Odometry after;
  ASSERT_TRUE(waitForOdometry(t, after)) << "no odometry after a gap of 5 s";
  const msd_vo::OdometryInfo info = infoAt(t);
  const SyntheticFrames& seq = sequence();
  const Eigen::Isometry3d truth = seq.ground_truth[static_cast<std::size_t>(index_before)].inverse() *
                                  seq.ground_truth[static_cast<std::size_t>(last_index_)];
  const Eigen::Isometry3d estimated = toEigen(before.pose.pose).inverse() * toEigen(after.pose.pose);
  const double error = (estimated.translation() - truth.translation()).norm();
  std::printf("  after the gap: %s, moved %.3f m (truth %.3f m), twist %.3f m/s\n", info.status.c_str(),
              estimated.translation().norm(), truth.translation().norm(), after.twist.twist.linear.z);
  // The prediction over a gap is clamped to 3 frame steps: even a failed frame stays within that.
  EXPECT_LT(error, 3.0 * truth.translation().norm() + 0.1) << "the pose jumped over the gap";
  for (double v : { after.twist.twist.linear.x, after.twist.twist.linear.y, after.twist.twist.linear.z,
                    after.twist.twist.angular.x, after.twist.twist.angular.y, after.twist.twist.angular.z })
    EXPECT_TRUE(std::isfinite(v));
  if (info.ok)
  {
    EXPECT_LT(error, 0.1 * truth.translation().norm() + 0.05) << "a tracked frame after a gap must be accurate";
    EXPECT_LT(std::abs(after.twist.twist.linear.z), truth.translation().norm() / 5.0 + 0.1) << "the twist is the "
                                                                                               "motion over the whole "
                                                                                               "5.1 s";
  }
  recover(0, "a gap of 5 s");
}

TEST_F(RobustnessTest, DroppedRightImagesGiveNoOutput)
{
  recover(1, "the previous test");
  std::vector<ros::Time> stamps;
  for (int i = 0; i < 8; ++i)
  {
    stamps.push_back(step([](StereoSet& s) { s.right.reset(); }, false));
    ros::WallDuration(kFrameStep).sleep();
  }
  ros::WallDuration(kSilence).sleep();
  for (const ros::Time& t : stamps)
  {
    EXPECT_TRUE(infosAt(t).empty()) << "an incomplete set was processed";
    EXPECT_TRUE(odometryAt(t).empty());
  }
  recover(0, "left-only sets");
}

TEST_F(RobustnessTest, OnlyOneCameraPublishingWarnsAndGivesNoOutput)
{
  recover(1, "the previous test");
  const std::size_t mark = outputs_.logSize();
  std::vector<ros::Time> stamps;
  const std::vector<std::string> texts = { "no synchronised stereo set", stereo_ + "/left/image_rect",
                                           "0 on " + stereo_ + "/right/image_rect" };
  // The check runs every sync_check_period on a wall timer: one whole period of left-only input
  // lies within two periods and a bit.
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(2.0 * sync_check_period_ + 2.0);
  while (ros::ok() && ros::WallTime::now() < end && !findLog(mark, rosgraph_msgs::Log::WARN, texts))
  {
    stamps.push_back(step(
        [](StereoSet& s) {
          s.right.reset();
          s.right_info.reset();
        },
        false));
    ros::WallDuration(kFrameStep).sleep();
  }
  std::string message;
  EXPECT_TRUE(waitFor([&] { return findLog(mark, rosgraph_msgs::Log::WARN, texts, &message); }, 1.0))
      << "no warning naming the topics after " << stamps.size() << " left-only sets (sync_check_period "
      << sync_check_period_ << " s)";
  std::printf("  %zu left-only sets; /rosout: %s\n", stamps.size(), message.c_str());
  for (const ros::Time& t : stamps)
  {
    EXPECT_TRUE(infosAt(t).empty()) << "an incomplete set was processed";
    EXPECT_TRUE(odometryAt(t).empty());
  }
  recover(0, "left-only input");
}

TEST_F(RobustnessTest, BurstFasterThanProcessingKeepsMemoryBounded)
{
  recover(1, "the previous test");
  // Twice the size (768 kB per set): 200 sets queued without bound would add 150 MB.
  const cv::Size size(2 * kWidth, 2 * kHeight);
  const msd_vo::StereoCamera c = scaledCamera(size);
  const long rss_before = procStatusKb(pid_, "VmRSS");
  ASSERT_GT(rss_before, 0);
  std::atomic<bool> sampling{ true };
  std::atomic<long> rss_peak{ rss_before };
  std::thread sampler([&] {
    while (sampling)
    {
      rss_peak = std::max(rss_peak.load(), procStatusKb(pid_, "VmRSS"));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const std::size_t infos_before = [&] {
    std::lock_guard<std::mutex> lock(outputs_.mutex);
    return outputs_.info.size();
  }();
  const ros::WallTime started = ros::WallTime::now();
  const SyntheticFrames& seq = sequence();
  for (int i = 0; i < burst_frames_; ++i)
  {
    stamp_ += ros::Duration(kFrameStep);
    last_index_ = nextIndex();
    StereoSet set = goodSet(last_index_, stamp_);
    set.setImages(upscaled(seq.left[static_cast<std::size_t>(last_index_)], size),
                  upscaled(seq.right[static_cast<std::size_t>(last_index_)], size));
    set.left_info = makeCameraInfo(c, size.width, size.height, 0.0, stamp_, "camera_left_optical");
    set.right_info = makeCameraInfo(c, size.width, size.height, -c.fx * c.baseline, stamp_, "camera_right_optical");
    publish(set);
  }
  const double publish_seconds = (ros::WallTime::now() - started).toSec();
  // The node answers what it kept; wait until it has been quiet for a while.
  std::size_t answered = 0;
  for (;;)
  {
    std::size_t now_answered;
    {
      std::lock_guard<std::mutex> lock(outputs_.mutex);
      now_answered = outputs_.info.size() - infos_before;
    }
    if (now_answered == answered && now_answered > 0 && (ros::WallTime::now() - started).toSec() > 2.0)
      break;
    answered = now_answered;
    if ((ros::WallTime::now() - started).toSec() > 60.0)
      break;
    ros::WallDuration(1.0).sleep();
  }
  sampling = false;
  sampler.join();
  const long rss_after = procStatusKb(pid_, "VmRSS");
  std::printf("  burst: %d sets of %dx%d published in %.2f s, %zu answered; manager VmRSS %ld kB before, peak "
              "%ld kB, after %ld kB\n",
              burst_frames_, size.width, size.height, publish_seconds, answered, rss_before, rss_peak.load(),
              rss_after);
  EXPECT_GT(answered, 0u) << "the node answered nothing of the burst";
  EXPECT_LE(answered, static_cast<std::size_t>(burst_frames_));
  EXPECT_LT(static_cast<double>(rss_peak.load() - rss_before) / 1024.0, burst_memory_bound_mb_)
      << "the manager's memory grew by " << (rss_peak.load() - rss_before) / 1024 << " MB in the burst";
  EXPECT_EQ(pidOf(manager_), pid_) << "the manager restarted";
  recover(0, "the burst");  // the calibration changes back: tracking restarts
}

// ---------------------------------------------------------------------------------------------
// Texture loss in the middle of a drive (issue 6, "Faults and long runs").

TEST_F(RobustnessTest, TextureLossFollowsTheExtrapolationAndResumes)
{
  constexpr int kGood = 6;   // frames 0..5 before the gap
  constexpr int kBlack = 5;  // frames 6..10 black: the camera drives on, blind
  constexpr int kAfter = 5;  // frames 11..15
  restartSequence();
  std::vector<ros::Time> stamps;
  for (int i = 0; i < kGood + kBlack + kAfter; ++i)
  {
    const bool black = i >= kGood && i < kGood + kBlack;
    stamps.push_back(step(black ? Spoil([](StereoSet& s) {
      s.setImages(cv::Mat::zeros(kHeight, kWidth, CV_8UC1), cv::Mat::zeros(kHeight, kWidth, CV_8UC1));
    })
                                : Spoil()));
  }
  const SyntheticFrames& seq = sequence();
  std::vector<Eigen::Isometry3d> pose(stamps.size());
  std::vector<msd_vo::OdometryInfo> info(stamps.size());
  std::vector<nav_msgs::Odometry> odometry(stamps.size());
  for (std::size_t i = 0; i < stamps.size(); ++i)
  {
    ASSERT_TRUE(waitForOdometry(stamps[i], odometry[i])) << "no odometry for frame " << i;
    pose[i] = toEigen(odometry[i].pose.pose);
    info[i] = infoAt(stamps[i]);
  }
  std::printf("  frame status            x [m]   z [m]  truth x  truth z  cov xx [m^2]\n");
  for (std::size_t i = 0; i < stamps.size(); ++i)
  {
    std::printf("  %5zu %-16s %7.3f %7.3f %8.3f %8.3f  %.3g\n", i, info[i].status.c_str(), pose[i].translation().x(),
                pose[i].translation().z(), seq.ground_truth[i].translation().x(), seq.ground_truth[i].translation().z(),
                odometry[i].pose.covariance[0]);
  }
  EXPECT_EQ(info[0].status, "first_frame");
  for (int i = 1; i < kGood; ++i)
    EXPECT_TRUE(info[static_cast<std::size_t>(i)].ok) << "frame " << i;

  // During the gap: flagged, large covariance, the pose on the constant-velocity extrapolation.
  const Eigen::Isometry3d motion = pose[kGood - 2].inverse() * pose[kGood - 1];
  Eigen::Isometry3d expected = pose[kGood - 1];
  for (int i = kGood; i < kGood + kBlack; ++i)
  {
    const std::size_t k = static_cast<std::size_t>(i);
    expected = expected * motion;
    EXPECT_FALSE(info[k].ok);
    EXPECT_EQ(info[k].status, "too_few_corners");
    EXPECT_GE(odometry[k].pose.covariance[0], failure_variance_ * (i - kGood + 1) * 0.5) << "the covariance grows by "
                                                                                            "failure_variance per lost "
                                                                                            "frame";
    EXPECT_LT((pose[k].translation() - expected.translation()).norm(), 1e-3) << "frame " << i;
    EXPECT_LT(angleOf(pose[k].inverse() * expected), 1e-4);
  }
  // Resumes on the first good frame: matched against the last good frame before the gap.
  const std::size_t first_after = static_cast<std::size_t>(kGood + kBlack);
  EXPECT_TRUE(info[first_after].ok) << "tracking did not resume on the first good frame: " << info[first_after].reason;
  bool resumed = false;
  for (std::size_t i = first_after; i < stamps.size(); ++i)
    resumed = resumed || info[i].ok;
  ASSERT_TRUE(resumed);
  for (std::size_t i = first_after + 1; i < stamps.size(); ++i)
    EXPECT_TRUE(info[i].ok) << "frame " << i;
  // No jump: after the gap the pose is back on the ground truth (the odometry started at frame 0),
  // as close as before the gap; the step from the last blind pose is the extrapolation's error only.
  const double error_before = (pose[kGood - 1].translation() - seq.ground_truth[kGood - 1].translation()).norm();
  const double error_after = (pose[first_after].translation() - seq.ground_truth[first_after].translation()).norm();
  const double extrapolation_error =
      (pose[first_after - 1].translation() - seq.ground_truth[first_after - 1].translation()).norm();
  const double step_length =
      (seq.ground_truth[first_after].translation() - seq.ground_truth[first_after - 1].translation()).norm();
  std::printf("  position error: %.3f m before the gap, %.3f m at its end (extrapolated), %.3f m on resuming\n",
              error_before, extrapolation_error, error_after);
  EXPECT_LT(error_after, error_before + 0.15) << "the pose after the gap is off the ground truth";
  EXPECT_LT((pose[first_after].translation() - pose[first_after - 1].translation()).norm(),
            step_length + extrapolation_error + 0.05)
      << "the pose jumped on resuming";
  EXPECT_LT(odometry[stamps.size() - 1].pose.covariance[0], 1.0) << "the covariance stays large after resuming";
}

// After the burst: its memory check must not see the heap a 4K frame leaves behind.
TEST_F(RobustnessTest, VeryLargeFramesDoNotCrash)
{
  recover(1, "the previous test");
  // Tiles of the synthetic frames: a scaled-up frame would be too smooth for FAST, while tiles keep
  // the corners, the texture and the stereo disparities of the original (4K in features, too).
  const cv::Size size(3840, 2160);
  msd_vo::StereoCamera c = sequence().options.camera;
  c.cx = 0.5 * (size.width - 1);
  c.cy = 0.5 * (size.height - 1);
  const auto tiled = [size](const cv::Mat& image) {
    cv::Mat out;
    cv::repeat(image, size.height / image.rows + 1, size.width / image.cols + 1, out);
    return out(cv::Rect(0, 0, size.width, size.height)).clone();
  };
  const Spoil to4k = [&](StereoSet& s) {
    const SyntheticFrames& seq = sequence();
    s.setImages(tiled(seq.left[static_cast<std::size_t>(last_index_)]),
                tiled(seq.right[static_cast<std::size_t>(last_index_)]));
    s.left_info = makeCameraInfo(c, size.width, size.height, 0.0, s.left->header.stamp, "camera_left_optical");
    s.right_info =
        makeCameraInfo(c, size.width, size.height, -c.fx * c.baseline, s.left->header.stamp, "camera_right_optical");
  };
  for (int i = 0; i < 2; ++i)
  {
    const ros::WallTime started = ros::WallTime::now();
    const ros::Time t = step(to4k, true, 120.0);
    const std::vector<msd_vo::OdometryInfo> infos = infosAt(t);
    ASSERT_FALSE(infos.empty()) << "no answer to a 3840x2160 set within 120 s";
    std::printf("  3840x2160 set %d: %s, %d corners, core %.0f ms, answered after %.1f s; manager VmRSS %ld kB\n", i,
                infos.front().status.c_str(), infos.front().corners_left, infos.front().total_ms,
                (ros::WallTime::now() - started).toSec(), procStatusKb(pid_, "VmRSS"));
  }
  // Back to the usual camera: the calibration changed, so tracking restarts.
  recover(0, "3840x2160 sets");
}

// Runs last.
TEST_F(RobustnessTest, ManagerSurvivedEverything)
{
  EXPECT_EQ(pidOf(manager_), pid_) << "the nodelet manager was restarted (crashed?)";
  recover(1, "all the tests");
  std::printf("manager %s: pid %d, VmRSS %ld kB, VmHWM %ld kB\n", manager_.c_str(), pid_, procStatusKb(pid_, "VmRSS"),
              procStatusKb(pid_, "VmHWM"));
}

}  // namespace

int main(int argc, char** argv)
{
  return msd_vo::test::runTestsWithSpinner(argc, argv, "robustness_test");
}
