// The IMU-aided motion prediction inside StereoOdometry (issue 13), on synthetic drives rendered
// in memory with their exact gyro (the derivative of the continuous trajectory): which prediction
// each frame uses and why, how good it is, the bias estimate on a drive, a fast-turn drive that
// constant velocity loses and the gyro does not, and every gyro fault falling back to constant
// velocity without a jump in the pose.

#include "msd_vo/core/stereo_odometry.h"
#include "msd_vo/dataset/imu_data.h"
#include "msd_vo/sim/scenarios.h"

#include "pose_comparison.h"
#include "synthetic_drive.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{

/// 40 frames of the default street (see SyntheticDrive).
const SyntheticDrive& street()
{
  static const SyntheticDrive d(40);
  return d;
}

/// 70 frames of the fast-turn scenario, 640 x 200 px: its first two turns.
const SyntheticDrive& fastTurns()
{
  static const SyntheticDrive d(70, 640, 200,
                                [](const SyntheticSequenceOptions& o) { return makeScenarioTrajectory("fast_turns", o); });
  return d;
}

/// The drive's gyro at 200 Hz without noise and bias (a perfect IMU).
std::vector<ImuSample> exactGyro(const SyntheticDrive& drive)
{
  SyntheticImuParams perfect;
  perfect.gyro_noise_density = perfect.gyro_bias_random_walk = perfect.gyro_bias_sigma = 0.0;
  perfect.accel_noise_density = perfect.accel_bias_random_walk = perfect.accel_bias_sigma = 0.0;
  return synthesizeImu(*drive.trajectory.motion, drive.trajectory.times.back(), perfect, 1);
}

StereoOdometryParams withImu()
{
  StereoOdometryParams p;
  p.imu.enabled = true;
  return p;
}

/// Runs @p drive through @p odometry, giving it before each frame the samples up to that frame's
/// time (as a live IMU); @p fault may change or drop a sample (return false to drop it).
std::vector<FrameResult> runWithGyro(const SyntheticDrive& drive, StereoOdometry& odometry,
                                     std::vector<ImuSample> samples,
                                     const std::function<bool(ImuSample&)>& fault = {},
                                     std::vector<GyroSampleStatus>* statuses = nullptr)
{
  odometry.setCameraFromImu(Eigen::Quaterniond(syntheticCameraFromImu().linear()));
  std::vector<FrameResult> results;
  std::size_t next = 0;
  for (int i = 0; i < drive.options.frames; ++i)
  {
    for (; next < samples.size() && samples[next].stamp <= drive.stamp(i) + 1e-9; ++next)
    {
      ImuSample s = samples[next];
      if (fault && !fault(s))
        continue;
      const GyroSampleStatus status = odometry.addGyroSample(s.stamp, s.gyro);
      if (statuses)
        statuses->push_back(status);
    }
    results.push_back(odometry.process(drive.left[i], drive.right[i], drive.stamp(i)));
  }
  return results;
}

double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

/// Ground-truth motion of frame i (camera i-1 <- camera i).
Eigen::Isometry3d trueMotion(const SyntheticDrive& drive, int i)
{
  return drive.ground_truth[i - 1].inverse() * drive.ground_truth[i];
}

int lostFrames(const std::vector<FrameResult>& results)
{
  return static_cast<int>(std::count_if(results.begin(), results.end(), [](const FrameResult& r) {
    return r.status != TrackingStatus::Ok && r.status != TrackingStatus::FirstFrame;
  }));
}

TEST(ImuPrediction, DisabledIsBitwiseTheConstantVelocityRunAndSaysWhy)
{
  const SyntheticDrive& d = street();
  const std::vector<FrameResult> plain = d.run();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  std::vector<GyroSampleStatus> statuses;
  const std::vector<FrameResult> offered = runWithGyro(d, odometry, exactGyro(d), {}, &statuses);
  ASSERT_FALSE(statuses.empty());
  EXPECT_FALSE(statuses.front().accepted);
  EXPECT_NE(statuses.front().reason.find("imu/enabled is false"), std::string::npos);
  for (int i = 0; i < d.options.frames; ++i)
  {
    EXPECT_TRUE(bitwiseEqual(plain[i].pose, offered[i].pose)) << i;
    if (i >= 2)
    {
      EXPECT_EQ(offered[i].prediction, PredictionSource::ConstantVelocity) << i;
      EXPECT_EQ(offered[i].prediction_reason, "imu/enabled is false") << i;
    }
  }
  EXPECT_EQ(offered[0].prediction, PredictionSource::None);
  EXPECT_EQ(offered[1].prediction, PredictionSource::None);  // no motion known yet
}

TEST(ImuPrediction, ExactGyroPredictsTheRotationOfEveryFrame)
{
  const SyntheticDrive& d = fastTurns();
  StereoOdometry odometry(d.options.camera, withImu());
  const std::vector<FrameResult> results = runWithGyro(d, odometry, exactGyro(d));
  const std::vector<FrameResult> plain = d.run();
  double worst_imu = 0.0;
  double worst_cv = 0.0;
  for (int i = 1; i < d.options.frames; ++i)
  {
    ASSERT_EQ(results[i].prediction, PredictionSource::Imu) << i << ": " << results[i].prediction_reason;
    EXPECT_EQ(results[i].prediction_reason, "") << i;
    worst_imu = std::max(worst_imu, rotationError(results[i].predicted_motion, trueMotion(d, i)));
    if (i >= 2 && plain[i].prediction == PredictionSource::ConstantVelocity)
      worst_cv = std::max(worst_cv, rotationError(plain[i].predicted_motion, trueMotion(d, i)));
  }
  // The gyro's rotation is exact to the integration (200 Hz) and to the bias the frames estimate
  // from the visual rotations (measured: worst 3.45e-4 rad since the refiner's descent was mended
  // on 2026-12-24, 2.09e-4 before); constant velocity is off by the change of the yaw rate over a
  // frame (several degrees in these turns).
  EXPECT_LT(worst_imu, 4.5e-4);
  EXPECT_GT(worst_cv, 0.03);
}

TEST(ImuPrediction, FastTurnsLoseFramesWithConstantVelocityButNotWithTheGyro)
{
  const SyntheticDrive& d = fastTurns();
  // A yaw rate of more than 120 deg/s in the drive.
  double peak = 0.0;
  for (double t = 0.0; t < d.trajectory.times.back(); t += 0.005)
    peak = std::max(peak, std::abs(d.trajectory.motion->stateAt(t).angular_velocity.z()));
  EXPECT_GT(peak * 180.0 / M_PI, 120.0);

  const std::vector<FrameResult> plain = d.run();
  StereoOdometry odometry(d.options.camera, withImu());
  const std::vector<FrameResult> gyro = runWithGyro(d, odometry, exactGyro(d));
  EXPECT_GE(lostFrames(plain), 1);
  EXPECT_EQ(lostFrames(gyro), 0);
  // And the end pose is closer to the truth.
  const auto endError = [&](const std::vector<FrameResult>& r) {
    return (r.back().pose.translation() - d.ground_truth.back().translation()).norm();
  };
  EXPECT_LT(endError(gyro), 0.7 * endError(plain)) << endError(gyro) << " m vs " << endError(plain) << " m";
}

TEST(ImuPrediction, GyroBiasIsLearntOnTheDrive)
{
  const SyntheticDrive& d = street();
  const Eigen::Vector3d bias(0.02, -0.015, 0.01);  // [rad/s], IMU frame
  StereoOdometryParams p = withImu();
  p.imu.bias_adaptation = 0.2;
  p.imu.bias_min_inliers = 15;  // the small images of the test drive have 20-60 inliers
  StereoOdometry odometry(d.options.camera, p);
  const std::vector<FrameResult> results = runWithGyro(d, odometry, exactGyro(d), [&](ImuSample& s) {
    s.gyro += bias;
    return true;
  });
  EXPECT_EQ(lostFrames(results), 0);
  EXPECT_LT((results.back().gyro_bias - bias).norm(), 0.004) << results.back().gyro_bias.transpose();
  EXPECT_GT(results[5].gyro_bias.norm(), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Gyro faults: constant velocity with the reason, no jump in the pose, the gyro back afterwards

struct GyroFault
{
  const char* name;
  std::function<bool(ImuSample&)> apply;  // applied to the samples of frames 10..19 (1.0 s .. 2.0 s)
  const char* reason;                     // expected in prediction_reason during the fault
  bool recovers;                          // the gyro is used again after the fault
};

bool inFault(const ImuSample& s)
{
  return s.stamp > 0.95 && s.stamp < 2.0;
}

class GyroFaults : public ::testing::TestWithParam<GyroFault>
{
};

TEST_P(GyroFaults, FallBackToConstantVelocityWithoutAJump)
{
  const GyroFault& fault = GetParam();
  const SyntheticDrive& d = street();
  // Never a jump: every frame's motion is as close to the true one as in the run without a gyro
  // (within twice its worst error on this drive).
  static const std::vector<FrameResult> plain = d.run();
  double worst_translation = 0.01, worst_rotation = 1e-4;
  for (int i = 1; i < d.options.frames; ++i)
  {
    worst_translation = std::max(worst_translation, (plain[i].motion.translation() - trueMotion(d, i).translation()).norm());
    worst_rotation = std::max(worst_rotation, rotationError(plain[i].motion, trueMotion(d, i)));
  }
  StereoOdometry odometry(d.options.camera, withImu());
  std::vector<GyroSampleStatus> statuses;
  const std::vector<FrameResult> results = runWithGyro(d, odometry, exactGyro(d), fault.apply, &statuses);
  bool said = false;
  for (int i = 1; i < d.options.frames; ++i)
  {
    const FrameResult& r = results[i];
    EXPECT_LT((r.motion.translation() - trueMotion(d, i).translation()).norm(), 2.0 * worst_translation)
        << fault.name << " " << i;
    EXPECT_LT(rotationError(r.motion, trueMotion(d, i)), 2.0 * worst_rotation) << fault.name << " " << i;
    EXPECT_TRUE(r.pose.matrix().allFinite());
    EXPECT_EQ(r.status, TrackingStatus::Ok) << fault.name << " " << i << ": " << r.reason;
    if (i >= 11 && i <= 19)
    {
      EXPECT_NE(r.prediction, PredictionSource::Imu) << fault.name << " " << i;
      said = said || r.prediction_reason.find(fault.reason) != std::string::npos;
    }
    if (i >= 23 && fault.recovers)
    {
      EXPECT_EQ(r.prediction, PredictionSource::Imu) << fault.name << " " << i << ": " << r.prediction_reason;
    }
    if (i < 10)
    {
      EXPECT_EQ(r.prediction, PredictionSource::Imu) << fault.name << " " << i;
    }
  }
  EXPECT_TRUE(said) << fault.name << ": no frame said '" << fault.reason << "'";
}

const double kNan = std::numeric_limits<double>::quiet_NaN();

INSTANTIATE_TEST_SUITE_P(
    ImuPrediction, GyroFaults,
    ::testing::Values(
        GyroFault{ "nan_rates",
                   [](ImuSample& s) {
                     if (inFault(s))
                       s.gyro.x() = kNan;
                     return true;
                   },
                   "stopped", true },
        GyroFault{ "beyond_the_range",
                   [](ImuSample& s) {
                     if (inFault(s))
                       s.gyro.z() = 80.0;  // a corrupt or saturated stream
                     return true;
                   },
                   "stopped", true },
        GyroFault{ "gap_of_seconds",
                   [](ImuSample& s) { return !inFault(s); },  // 1 s without samples
                   "stopped", true },
        GyroFault{ "out_of_order",
                   [](ImuSample& s) {
                     if (inFault(s))
                       s.stamp -= 0.5;  // stamps half a second in the past
                     return true;
                   },
                   "stopped", true },
        GyroFault{ "stops",
                   [](ImuSample& s) { return s.stamp < 0.95; },
                   "stopped", false }),
    [](const ::testing::TestParamInfo<GyroFault>& info) { return std::string(info.param.name); });

TEST(ImuPrediction, GapLongerThanTheBoundAcrossAFrameIntervalIsNamed)
{
  // Samples missing for 0.3 s around frame 15 only: the frames whose interval holds the gap say so.
  const SyntheticDrive& d = street();
  StereoOdometry odometry(d.options.camera, withImu());
  const std::vector<FrameResult> results =
      runWithGyro(d, odometry, exactGyro(d), [](ImuSample& s) { return !(s.stamp > 1.36 && s.stamp < 1.66); });
  int gap_frames = 0;
  for (const FrameResult& r : results)
    gap_frames += r.prediction_reason.find("gap of 0.3") != std::string::npos ? 1 : 0;
  EXPECT_GE(gap_frames, 1);
  EXPECT_EQ(results[20].prediction, PredictionSource::Imu);
  EXPECT_EQ(lostFrames(results), 0);
}

TEST(ImuPrediction, IsolatedBadSamplesAreBridgedAndSaidSo)
{
  // Every 7th sample NaN: the gyro still predicts, and the frame says what it bridged.
  const SyntheticDrive& d = street();
  StereoOdometry odometry(d.options.camera, withImu());
  int k = 0;
  const std::vector<FrameResult> results = runWithGyro(d, odometry, exactGyro(d), [&](ImuSample& s) {
    if (++k % 7 == 0)
      s.gyro.y() = kNan;
    return true;
  });
  for (int i = 1; i < d.options.frames; ++i)
  {
    ASSERT_EQ(results[i].prediction, PredictionSource::Imu) << i << ": " << results[i].prediction_reason;
    EXPECT_NE(results[i].prediction_reason.find("rejected gyro sample"), std::string::npos) << i;
    // Measured: every frame below 3e-6 rad but frame 39, 3.95e-4 rad (2.80e-4 with
    // window/scale_track_patches=false, 2.34e-4 before that and below 2e-4 before the refiner's
    // descent was mended).
    EXPECT_LT(rotationError(results[i].predicted_motion, trueMotion(d, i)), 5e-4) << i;
  }
}

}  // namespace
}  // namespace msd_vo

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
