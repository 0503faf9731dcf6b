// The nodelet with ~imu (issue 13): a fast-turn drive (yaw rate up to 169 deg/s) published as a
// camera and an IMU would, the IMU mounted rotated against base_link so that its rates only fit
// through tf. Checked, each step with an explicit deadline:
//   - with good IMU messages every frame after the first is predicted by the gyro ("imu" on
//     ~info) and tracked;
//   - IMU messages in a frame missing in tf: a throttled WARN naming the frame, constant velocity
//     on ~info with the reason, no jump in the pose; the gyro back once the frame is known;
//   - NaN rates, rates beyond the sensor range, stamps out of order: WARNs naming the problem,
//     the samples rejected (bridged when good ones surround them, "rejected" in ~info's reason);
//   - the IMU stopping: a WARN, constant velocity with "stopped" on ~info, the gyro back after.
//
// Private parameters (set in the .test file):
//   ~node (string, "/stereo_odometry")              namespace of the odometry's outputs
//   ~stereo (string, "/stereo")                     namespace of the camera topics
//   ~imu (string, "/imu/data")                      the IMU topic the odometry subscribes to
//   ~manager (string, "/stereo_odometry_manager")   the nodelet manager (its name on /rosout)

#include "msd_vo/OdometryInfo.h"
#include "msd_vo/dataset/imu_data.h"
#include "msd_vo/dataset/synthetic_sequence.h"
#include "msd_vo/sim/scenarios.h"

#include "rostest_support.h"

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace
{

namespace enc = sensor_msgs::image_encodings;
using msd_vo::test::kDeadline;
using msd_vo::test::makeCameraInfo;
using msd_vo::test::OutputRecorder;
using msd_vo::test::toEigen;
using msd_vo::test::toImage;
using msd_vo::test::waitFor;

constexpr int kWidth = 640;
constexpr int kHeight = 200;
constexpr int kFrames = 130;
constexpr double kStart = 100.0;      // stamp of frame 0 [s]
constexpr double kImuAhead = 0.05;    // the IMU messages run this far ahead of the images [s]
constexpr double kLogDeadline = 8.0;  // [s] of frames until a throttled message shows (throttle: 5 s)

/// The IMU's mounting: yawed by 90 deg and upside down against base_link (= the synthetic body).
Eigen::Quaterniond baseFromImu()
{
  return Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
}

/// The fast-turn drive and its IMU, in the IMU's own frame.
struct Drive
{
  msd_vo::SyntheticSequenceOptions options;
  msd_vo::SyntheticTrajectory trajectory;
  std::vector<cv::Mat> left, right;
  std::vector<msd_vo::ImuSample> imu;

  Drive()
  {
    options.cropImages(kWidth, kHeight);
    options.frames = kFrames;
    trajectory = msd_vo::makeScenarioTrajectory("fast_turns", options);
    const msd_vo::SyntheticWorld world = msd_vo::makeSyntheticWorld(options, trajectory);
    left.resize(kFrames);
    right.resize(kFrames);
    for (int i = 0; i < kFrames; ++i)
      msd_vo::renderSyntheticFrame(world, options, trajectory, static_cast<std::size_t>(i), left[i], right[i]);
    // The default MEMS noise, up to kImuAhead past the last frame; rates in the IMU frame.
    imu = msd_vo::synthesizeImu(*trajectory.motion, trajectory.times.back() + kImuAhead, msd_vo::SyntheticImuParams(),
                                11);
    const Eigen::Matrix3d imu_from_base = baseFromImu().conjugate().toRotationMatrix();
    for (msd_vo::ImuSample& s : imu)
    {
      s.gyro = imu_from_base * s.gyro;
      s.accel = imu_from_base * s.accel;
    }
  }
};

const Drive& drive()
{
  static const Drive d;
  return d;
}

/// What happens to an IMU message before it goes out: change it, or return false to drop it.
using ImuFault = std::function<bool(sensor_msgs::Imu&)>;

class ImuTest : public testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    ros::NodeHandle pnh("~");
    pnh.param<std::string>("node", node_, "/stereo_odometry");
    pnh.param<std::string>("stereo", stereo_, "/stereo");
    pnh.param<std::string>("imu", imu_topic_, "/imu/data");
    pnh.param<std::string>("manager", manager_, "/stereo_odometry_manager");
    static_broadcaster_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
    std::vector<geometry_msgs::TransformStamped> mounts(2);
    Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
    base_from_camera.linear() = msd_vo::bodyFromCamera();
    mounts[0] = tf2::eigenToTransform(base_from_camera);
    mounts[0].child_frame_id = "camera_left_optical";
    Eigen::Isometry3d base_from_imu = Eigen::Isometry3d::Identity();
    base_from_imu.linear() = baseFromImu().toRotationMatrix();
    mounts[1] = tf2::eigenToTransform(base_from_imu);
    mounts[1].child_frame_id = "imu_link";
    for (geometry_msgs::TransformStamped& m : mounts)
    {
      m.header.frame_id = "base_link";
      m.header.stamp = ros::Time(kStart);
    }
    static_broadcaster_->sendTransform(mounts);
    drive();  // render before the clock of any deadline starts
  }

  static void TearDownTestSuite()
  {
    static_broadcaster_.reset();
  }

  void SetUp() override
  {
    ros::NodeHandle nh;
    stereo_pubs_.advertise(nh, stereo_, 10);
    imu_pub_ = nh.advertise<sensor_msgs::Imu>(imu_topic_, 1000);
    outputs_.subscribe(nh, node_, 1000);
    ASSERT_TRUE(waitFor(
        [this] {
          return stereo_pubs_.connected() && imu_pub_.getNumSubscribers() > 0 &&
                 outputs_.odometry_sub.getNumPublishers() > 0 &&
                 outputs_.info_sub.getNumPublishers() > 0 && outputs_.rosout_sub.getNumPublishers() >= 2;
        },
        60.0))
        << "the odometry did not connect to " << stereo_ << "/..., " << imu_topic_ << " and " << node_
        << "/... within 60 s";
    ros::WallDuration(0.2).sleep();
  }

  void TearDown() override
  {
    outputs_.shutdown();
  }

  static ros::Time stampOf(int frame)
  {
    return ros::Time(kStart) + ros::Duration(drive().trajectory.times[static_cast<std::size_t>(frame)]);
  }

  /// Publishes the IMU messages up to kImuAhead past frame @p frame (each through @p fault), then
  /// the frame, and waits for its ~info (lock-step: nothing is dropped however slow the machine).
  ros::Time publishFrame(int frame, const ImuFault& fault = ImuFault())
  {
    const Drive& d = drive();
    const double until = d.trajectory.times[static_cast<std::size_t>(frame)] + kImuAhead;
    for (; imu_next_ < d.imu.size() && d.imu[imu_next_].stamp <= until + 1e-9; ++imu_next_)
    {
      const msd_vo::ImuSample& s = d.imu[imu_next_];
      sensor_msgs::Imu msg;
      msg.header.stamp = ros::Time(kStart) + ros::Duration(s.stamp);
      msg.header.frame_id = "imu_link";
      msg.orientation_covariance[0] = -1.0;
      msg.angular_velocity.x = s.gyro.x();
      msg.angular_velocity.y = s.gyro.y();
      msg.angular_velocity.z = s.gyro.z();
      msg.linear_acceleration.x = s.accel.x();
      msg.linear_acceleration.y = s.accel.y();
      msg.linear_acceleration.z = s.accel.z();
      if (!fault || fault(msg))
        imu_pub_.publish(msg);
    }
    ros::WallDuration(0.02).sleep();  // the samples before the images, as on a live robot
    const ros::Time stamp = stampOf(frame);
    stereo_pubs_.publish(d.left[static_cast<std::size_t>(frame)], d.right[static_cast<std::size_t>(frame)],
                         d.options.camera, stamp);
    EXPECT_TRUE(waitFor([&] { return info(stamp) != nullptr; }, kDeadline))
        << "no ~info for frame " << frame << " within " << kDeadline << " s";
    return stamp;
  }

  /// The ~info of @p stamp (copied), or nullptr.
  std::unique_ptr<msd_vo::OdometryInfo> info(const ros::Time& stamp)
  {
    std::lock_guard<std::mutex> lock(outputs_.mutex);
    for (const msd_vo::OdometryInfo& i : outputs_.info)
    {
      if (i.header.stamp == stamp)
        return std::make_unique<msd_vo::OdometryInfo>(i);
    }
    return nullptr;
  }

  bool odometry(const ros::Time& stamp, nav_msgs::Odometry& out)
  {
    return waitFor(
        [&] {
          std::lock_guard<std::mutex> lock(outputs_.mutex);
          for (const nav_msgs::Odometry& o : outputs_.odometry)
          {
            if (o.header.stamp == stamp)
            {
              out = o;
              return true;
            }
          }
          return false;
        },
        2.0);
  }

  /// A WARN from the manager after @p mark containing every text (waits up to @p seconds).
  bool warned(std::size_t mark, const std::vector<std::string>& texts, double seconds = 2.0)
  {
    std::string found;
    const bool ok = waitFor(
        [&] { return outputs_.countLog({ mark, rosgraph_msgs::Log::WARN, manager_, texts }, &found) > 0; }, seconds);
    if (ok)
      std::printf("  /rosout: %s\n", found.c_str());
    return ok;
  }

  /// Publishes frames through @p fault until the manager WARNs with @p texts (throttled: at most
  /// kLogDeadline of frames), at least @p min_frames; returns their stamps.
  std::vector<ros::Time> faultUntilWarned(const ImuFault& fault, int min_frames, const std::vector<std::string>& texts)
  {
    const std::size_t mark = outputs_.logSize();
    std::vector<ros::Time> stamps;
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(kLogDeadline);
    while (ros::ok() && frame_ < kFrames)
    {
      stamps.push_back(publishFrame(frame_++, fault));
      if (static_cast<int>(stamps.size()) >= min_frames && warned(mark, texts, 0.0))
        break;
      if (ros::WallTime::now() > end)
        break;
      ros::WallDuration(0.2).sleep();
    }
    EXPECT_TRUE(warned(mark, texts)) << "no WARN from " << manager_ << " containing '" << texts.front() << "'"
                                     << (texts.size() > 1 ? " and '" + texts.back() + "'" : "");
    return stamps;
  }

  /// No jump: each published pose is within a frame's worth of this drive's motion of the one before
  /// (6 m/s and 17 deg per frame at most).
  void expectNoJump(const std::vector<ros::Time>& stamps)
  {
    for (const ros::Time& t : stamps)
    {
      nav_msgs::Odometry now, before;
      ASSERT_TRUE(odometry(t, now)) << "no odometry at " << t;
      if (!odometry(t - ros::Duration(0.1), before))
        continue;
      const Eigen::Isometry3d step = toEigen(before.pose.pose).inverse() * toEigen(now.pose.pose);
      EXPECT_TRUE(step.matrix().allFinite());
      EXPECT_LT(step.translation().norm(), 1.0) << "the pose jumped at " << t;
      EXPECT_LT(Eigen::AngleAxisd(step.linear()).angle(), 25.0 * M_PI / 180.0) << "the pose jumped at " << t;
    }
  }

  /// Good frames until ~info says "imu" again (at most @p frames); true when it did.
  bool gyroBack(int frames = 4)
  {
    for (int k = 0; k < frames && frame_ < kFrames; ++k)
    {
      const std::unique_ptr<msd_vo::OdometryInfo> i = info(publishFrame(frame_++));
      if (i && i->prediction == "imu")
        return true;
    }
    return false;
  }

  /// Frames whose faulty samples were all bridged: "imu" with the note on ~info, no jump.
  void expectBridged(const std::vector<ros::Time>& stamps)
  {
    ASSERT_GE(stamps.size(), 3u);
    for (const ros::Time& t : stamps)
    {
      const std::unique_ptr<msd_vo::OdometryInfo> i = info(t);
      ASSERT_TRUE(i);
      EXPECT_EQ(i->prediction, "imu") << i->prediction_reason;
      EXPECT_NE(i->prediction_reason.find("rejected gyro sample"), std::string::npos) << i->prediction_reason;
      EXPECT_TRUE(i->ok) << i->reason;
    }
    std::printf("  ~info: %s: %s\n", info(stamps.back())->prediction.c_str(),
                info(stamps.back())->prediction_reason.c_str());
    expectNoJump(stamps);
  }

  static std::string node_, stereo_, imu_topic_, manager_;
  static std::unique_ptr<tf2_ros::StaticTransformBroadcaster> static_broadcaster_;
  static int frame_;             // next frame of the drive to publish (the tests go on along it)
  static std::size_t imu_next_;  // next IMU sample

  msd_vo::test::StereoPublishers stereo_pubs_;
  ros::Publisher imu_pub_;
  OutputRecorder outputs_;
};

std::string ImuTest::node_, ImuTest::stereo_, ImuTest::imu_topic_, ImuTest::manager_;
std::unique_ptr<tf2_ros::StaticTransformBroadcaster> ImuTest::static_broadcaster_;
int ImuTest::frame_ = 0;
std::size_t ImuTest::imu_next_ = 0;

TEST_F(ImuTest, GyroThroughTfPredictsAndTracksTheFastTurns)
{
  int imu = 0, tracked = 0;
  for (; frame_ < 70; ++frame_)
  {
    const std::unique_ptr<msd_vo::OdometryInfo> i = info(publishFrame(frame_));
    ASSERT_TRUE(i);
    if (frame_ == 0)
      continue;
    EXPECT_EQ(i->prediction, "imu") << "frame " << frame_ << ": " << i->prediction_reason;
    imu += i->prediction == "imu";
    tracked += i->ok;
  }
  EXPECT_EQ(tracked, 69) << "frames lost in the fast turns with the gyro";
  std::printf("  69 frames after the first: %d predicted by the gyro, %d tracked\n", imu, tracked);
  // The end pose follows the ground truth (base_link = the synthetic body: base in odom = truth).
  nav_msgs::Odometry last;
  ASSERT_TRUE(odometry(stampOf(69), last));
  const std::vector<Eigen::Isometry3d> truth = drive().trajectory.groundTruth();
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
  base_from_camera.linear() = msd_vo::bodyFromCamera();
  const Eigen::Isometry3d expected = base_from_camera * truth[69] * base_from_camera.inverse();
  const double error = (toEigen(last.pose.pose).translation() - expected.translation()).norm();
  EXPECT_LT(error, 0.05 * drive().trajectory.path_length) << error << " m";
  std::printf("  end pose %.3f m from the truth\n", error);
}

TEST_F(ImuTest, ImuStoppingFallsBackWithAWarningAndResumes)
{
  const std::vector<ros::Time> stamps =
      faultUntilWarned([](sensor_msgs::Imu&) { return false; }, 3, { "no gyro prediction", "stopped" });
  ASSERT_GE(stamps.size(), 3u);
  const std::unique_ptr<msd_vo::OdometryInfo> last = info(stamps.back());
  ASSERT_TRUE(last);
  EXPECT_EQ(last->prediction, "constant_velocity");
  EXPECT_NE(last->prediction_reason.find("stopped"), std::string::npos) << last->prediction_reason;
  std::printf("  ~info: %s: %s\n", last->prediction.c_str(), last->prediction_reason.c_str());
  expectNoJump(stamps);
  EXPECT_TRUE(gyroBack()) << "the gyro was not used again after it resumed";
}

TEST_F(ImuTest, ImuFrameMissingInTfIsRejectedWithAWarningAndFallsBack)
{
  const std::vector<ros::Time> stamps = faultUntilWarned(
      [](sensor_msgs::Imu& m) {
        m.header.frame_id = "imu_unmounted";
        return true;
      },
      3, { "imu_unmounted", "rejected" });
  ASSERT_GE(stamps.size(), 3u);
  const std::unique_ptr<msd_vo::OdometryInfo> last = info(stamps.back());
  ASSERT_TRUE(last);
  EXPECT_EQ(last->prediction, "constant_velocity");
  EXPECT_NE(last->prediction_reason.find("stopped"), std::string::npos) << last->prediction_reason;
  std::printf("  ~info: %s: %s\n", last->prediction.c_str(), last->prediction_reason.c_str());
  expectNoJump(stamps);
  EXPECT_TRUE(gyroBack()) << "the gyro was not used again once its frame was in tf";
}

/// A fault on every third sample: the good ones around each bad one bridge it, the gyro still predicts.
TEST_F(ImuTest, NanRatesAreRejectedWithAWarningAndBridged)
{
  int k = 0;
  const std::vector<ros::Time> stamps = faultUntilWarned(
      [&k](sensor_msgs::Imu& m) {
        if (++k % 3 == 0)
          m.angular_velocity.y = std::numeric_limits<double>::quiet_NaN();
        return true;
      },
      3, { "rejected", "not finite" });
  expectBridged(stamps);
}

TEST_F(ImuTest, RatesBeyondTheSensorRangeAreRejectedWithAWarningAndBridged)
{
  int k = 0;
  const std::vector<ros::Time> stamps = faultUntilWarned(
      [&k](sensor_msgs::Imu& m) {
        if (++k % 3 == 0)
          m.angular_velocity.z = 400.0;  // a corrupt sample, far beyond imu/max_rate
        return true;
      },
      3, { "rejected", "beyond the sensor range" });
  expectBridged(stamps);
}

TEST_F(ImuTest, OutOfOrderStampsAreRejectedWithAWarning)
{
  int k = 0;
  const std::vector<ros::Time> stamps = faultUntilWarned(
      [&k](sensor_msgs::Imu& m) {
        if (++k % 4 == 0)
          m.header.stamp -= ros::Duration(0.3);  // a stale sample
        return true;
      },
      3, { "rejected", "out of order" });
  expectBridged(stamps);
}

}  // namespace

int main(int argc, char** argv)
{
  return msd_vo::test::runTestsWithSpinner(argc, argv, "imu_test");
}
