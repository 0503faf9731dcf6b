// StereoOdometry end to end on a short synthetic drive rendered in memory (dataset layer), with
// exact ground truth: accuracy, standing still, determinism, bad input, time going backwards,
// a lost frame and recovery, covariances, setPose / reset / setParams / setCamera.

#include "msd_vo/core/stereo_odometry.h"

#include "msd_vo/dataset/synthetic_sequence.h"
#include "msd_vo/eval/kitti_metric.h"

#include "pose_comparison.h"
#include "synthetic_drive.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <vector>

namespace msd_vo
{
namespace
{

/// The synthetic drive, rendered once for all tests: 50 frames (46 m, see SyntheticDrive), plus
/// ideal views of frame 0. Rendering takes a few seconds; the odometry about 5 ms a frame.
struct Drive : SyntheticDrive
{
  /// Frame 0's view without photometric effects (CV_32F), for stationary frames with new noise.
  cv::Mat ideal_left;
  cv::Mat ideal_right;
  /// The same at the full 1241 x 376 px of the default camera.
  StereoCamera full_camera = SyntheticSequenceOptions::kittiCamera();
  cv::Mat full_ideal_left;
  cv::Mat full_ideal_right;

  Drive() : SyntheticDrive(50)
  {
    const Eigen::Isometry3d& T_world_left = trajectory.T_world_left[0];
    const Eigen::Isometry3d T_world_right = T_world_left * Eigen::Translation3d(options.camera.baseline, 0, 0);
    const cv::Size size(options.width, options.height);
    ideal_left = world->renderView(options.camera, T_world_left, size);
    ideal_right = world->renderView(options.camera, T_world_right, size);
    const SyntheticSequenceOptions full;
    full_ideal_left = world->renderView(full_camera, T_world_left, cv::Size(full.width, full.height));
    full_ideal_right = world->renderView(full_camera, T_world_right, cv::Size(full.width, full.height));
  }
};

const Drive& drive()
{
  static const Drive d;
  return d;
}

/// Frame i's result of an undisturbed run with the default parameters, computed once.
const std::vector<FrameResult>& referenceRun()
{
  static const std::vector<FrameResult> results = drive().run();
  return results;
}

/// Processes frames [first, last) of the drive.
void feed(StereoOdometry& odometry, int first, int last, std::vector<FrameResult>* results = nullptr)
{
  drive().feed(odometry, first, last, results);
}

/// The drive's right images moved by the affine map @p warp (2 x 3, cubic interpolation): a right
/// camera that the calibration does not describe exactly.
std::vector<cv::Mat> warpedRightImages(const cv::Mat& warp)
{
  const Drive& d = drive();
  std::vector<cv::Mat> warped(d.right.size());
  for (std::size_t i = 0; i < d.right.size(); ++i)
    cv::warpAffine(d.right[i], warped[i], warp, d.right[i].size(), cv::INTER_CUBIC, cv::BORDER_REPLICATE);
  return warped;
}

/// Every frame of the drive with @p params and the right images @p right.
std::vector<FrameResult> runWithRightImages(const StereoOdometryParams& params, const std::vector<cv::Mat>& right)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, params);
  std::vector<FrameResult> results;
  for (std::size_t i = 0; i < d.left.size(); ++i)
    results.push_back(odometry.process(d.left[i], right[i], d.stamp(static_cast<int>(i))));
  return results;
}

/// Finite, symmetric (to rounding) and positive definite.
::testing::AssertionResult isCovariance(const Covariance6d& c)
{
  if (!c.allFinite())
    return ::testing::AssertionFailure() << "not finite:\n" << c;
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * c.cwiseAbs().maxCoeff())
    return ::testing::AssertionFailure() << "not symmetric:\n" << c;
  const Eigen::LLT<Covariance6d> llt(0.5 * (c + c.transpose()));
  if (llt.info() != Eigen::Success)
    return ::testing::AssertionFailure() << "not positive definite:\n" << c;
  return ::testing::AssertionSuccess();
}

// ---------------------------------------------------------------------------------------------

TEST(StereoOdometry, TracksTheSyntheticDriveAccurately)
{
  const std::vector<FrameResult>& results = referenceRun();
  ASSERT_EQ(results.size(), drive().ground_truth.size());
  EXPECT_EQ(results[0].status, TrackingStatus::FirstFrame);
  std::vector<Eigen::Isometry3d> estimate;
  for (std::size_t i = 0; i < results.size(); ++i)
  {
    if (i > 0)
    {
      EXPECT_EQ(results[i].status, TrackingStatus::Ok) << "frame " << i << ": " << results[i].reason;
    }
    EXPECT_GE(results[i].counts.inliers, i > 0 ? 20 : 0) << "frame " << i;
    estimate.push_back(results[i].pose);
  }
  // Measured when the test was written: 0.70 % and 0.0034 deg/m (segments of 20..80 % of the
  // 45.9 m path), end point 0.34 m off (0.73 % of the path). Tolerances: about twice that.
  const KittiMetricResult metric = computeKittiMetric(drive().ground_truth, estimate);
  const double end_error = translationDistance(estimate.back(), drive().ground_truth.back());
  std::cout << "synthetic drive, " << estimate.size() << " frames, " << drive().trajectory.path_length
            << " m: translational error " << metric.translation_error_percent << " %, rotational error "
            << metric.rotation_error_deg_per_m << " deg/m, end point " << end_error << " m off\n";
  EXPECT_EQ(metric.rule, SegmentRule::ShortSequence);
  EXPECT_LT(metric.translation_error_percent, 1.5);
  EXPECT_LT(metric.rotation_error_deg_per_m, 0.01);
  EXPECT_LT(end_error / drive().trajectory.path_length, 0.015) << "end point off by " << end_error << " m";
}

TEST(StereoOdometry, LearnsTheScaleOfARightCameraWithAnotherFocalLength)
{
  // The drive's right images stretched about cx by 0.42 % (a right camera whose focal length is
  // that much longer: 1 px at the left image border, u = 0, of this 480 px wide crop). Every frame
  // pair then turns wrongly (the depths of the two image sides are biased in opposite directions);
  // the learnt right-image scale finds the stretch and removes most of the error it adds.
  // Measured when the test was written: learnt 0.88 px, heading at the end 0.19 deg off against
  // 0.44 deg without learning and 0.11 deg on the drive as rendered.
  const Drive& d = drive();
  const double stretch_px = 1.0;
  const double cx = d.options.camera.cx;
  const double factor = 1.0 + stretch_px / cx;
  const std::vector<cv::Mat> stretched =
      warpedRightImages((cv::Mat_<double>(2, 3) << factor, 0.0, cx - factor * cx, 0.0, 1.0, 0.0));

  const auto run = [&](bool learn, const std::vector<cv::Mat>& right) {
    StereoOdometryParams params;
    params.estimator.estimate_right_scale = learn;
    return runWithRightImages(params, right);
  };
  const auto heading_error = [&](const std::vector<FrameResult>& results) {
    return rotationDistanceDeg(results.back().pose, d.ground_truth.back());
  };
  const std::vector<FrameResult> learnt = run(true, stretched);
  const std::vector<FrameResult> calibrated = run(false, stretched);
  for (std::size_t i = 1; i < learnt.size(); ++i)
    ASSERT_EQ(learnt[i].status, TrackingStatus::Ok) << "frame " << i << ": " << learnt[i].reason;
  // The drive as rendered, for the error the stretch adds.
  const std::vector<FrameResult>& plain = referenceRun();
  std::cout << "right image stretched by " << stretch_px << " px at u = 0: learnt " << learnt.back().right_scale_px
            << " px; rotation at the end " << heading_error(learnt) << " deg off, without learning "
            << heading_error(calibrated) << " deg (not stretched: " << heading_error(plain) << " deg)\n";
  EXPECT_NEAR(learnt.back().right_scale_px, stretch_px, 0.2);
  EXPECT_LT(heading_error(learnt) - heading_error(plain), 0.5 * (heading_error(calibrated) - heading_error(plain)));

  // On the drive as rendered the learnt value stays within the deadband: nothing is applied.
  for (std::size_t i = 0; i < plain.size(); ++i)
    EXPECT_LT(std::abs(plain[i].right_scale_px), StereoOdometryParams().odometry.right_scale_deadband_px) << "frame " << i;
}

TEST(StereoOdometry, AppliesALearntDisparityOffsetOnlyBeyondItsThreshold)
{
  // The drive's right images shifted right by 0.3 px (a rectification that leaves a disparity
  // offset): every depth is biased, far points most, and with them the scale of the translation.
  // The learnt offset passes odometry/disparity_offset_min_px within the first frames and removes
  // most of that error; with a threshold it never passes, it is learnt but never applied.
  const Drive& d = drive();
  const double shift_px = 0.3;
  const std::vector<cv::Mat> shifted = warpedRightImages((cv::Mat_<double>(2, 3) << 1.0, 0.0, shift_px, 0.0, 1.0, 0.0));
  const auto run = [&](double min_px) {
    StereoOdometryParams params;
    params.odometry.disparity_offset_min_px = min_px;
    return runWithRightImages(params, shifted);
  };
  const auto end_error = [&](const std::vector<FrameResult>& results) {
    return translationDistance(results.back().pose, d.ground_truth.back());
  };
  const std::vector<FrameResult> applied = run(StereoOdometryParams().odometry.disparity_offset_min_px);
  const std::vector<FrameResult> held = run(5.0);
  for (std::size_t i = 1; i < applied.size(); ++i)
  {
    ASSERT_EQ(applied[i].status, TrackingStatus::Ok) << "frame " << i << ": " << applied[i].reason;
    ASSERT_EQ(held[i].status, TrackingStatus::Ok) << "frame " << i << ": " << held[i].reason;
  }
  const std::vector<FrameResult>& plain = referenceRun();
  std::cout << "right image shifted by " << shift_px << " px: learnt " << applied.back().disparity_offset_px
            << " px, end point " << end_error(applied) << " m off; never applied: learnt "
            << held.back().disparity_offset_px << " px, " << end_error(held) << " m off (not shifted: "
            << end_error(plain) << " m)\n";
  EXPECT_NEAR(applied.back().disparity_offset_px, shift_px, 0.1);
  EXPECT_NEAR(held.back().disparity_offset_px, shift_px, 0.1);
  EXPECT_LT(end_error(applied) - end_error(plain), 0.5 * (end_error(held) - end_error(plain)));
}

TEST(StereoOdometry, CovariancesAreFiniteSymmetricPositiveDefinite)
{
  const std::vector<FrameResult>& results = referenceRun();
  EXPECT_TRUE(results[0].motion_covariance.isZero());  // no motion on the first frame
  EXPECT_TRUE(results[0].pose_covariance.isZero());
  for (std::size_t i = 1; i < results.size(); ++i)
  {
    ASSERT_EQ(results[i].status, TrackingStatus::Ok) << "frame " << i;
    EXPECT_TRUE(isCovariance(results[i].motion_covariance)) << "frame " << i;
    EXPECT_TRUE(isCovariance(results[i].pose_covariance)) << "frame " << i;
    // Far below the failure variance: these are real estimates.
    EXPECT_LT(results[i].motion_covariance.diagonal().maxCoeff(), 1.0) << "frame " << i;
  }
  // The pose covariance grows with the distance travelled.
  EXPECT_GT(results.back().pose_covariance.trace(), 2.0 * results[5].pose_covariance.trace());
}

TEST(StereoOdometry, DeterministicBitwise)
{
  // A second odometry object on the same frames, and one detecting on two threads: the same
  // poses to the last bit.
  StereoOdometryParams parallel;
  parallel.odometry.parallel_stereo = true;
  for (const StereoOdometryParams& params : { StereoOdometryParams(), parallel })
  {
    StereoOdometry odometry(drive().options.camera, params);
    std::vector<FrameResult> results;
    feed(odometry, 0, drive().options.frames, &results);
    for (std::size_t i = 0; i < results.size(); ++i)
    {
      EXPECT_TRUE(bitwiseEqual(results[i].pose, referenceRun()[i].pose)) << "frame " << i;
      EXPECT_TRUE(bitwiseEqual(results[i].motion_covariance, referenceRun()[i].motion_covariance)) << "frame " << i;
      EXPECT_EQ(results[i].counts.inliers, referenceRun()[i].counts.inliers) << "frame " << i;
    }
  }
}

TEST(StereoOdometry, RunAfterResetIsBitwiseTheFreshRun)
{
  // A looping bag: the drive, reset, the same drive again. Nothing learnt in the first pass
  // (the disparity offset included) may change the second.
  StereoOdometry odometry(drive().options.camera, StereoOdometryParams());
  feed(odometry, 0, drive().options.frames);
  odometry.reset();
  std::vector<FrameResult> results;
  feed(odometry, 0, drive().options.frames, &results);
  ASSERT_EQ(results.size(), referenceRun().size());
  for (std::size_t i = 0; i < results.size(); ++i)
  {
    EXPECT_TRUE(bitwiseEqual(results[i].pose, referenceRun()[i].pose)) << "frame " << i;
    EXPECT_TRUE(bitwiseEqual(results[i].motion_covariance, referenceRun()[i].motion_covariance)) << "frame " << i;
  }
}

TEST(StereoOdometry, FirstFrameStartsAtIdentity)
{
  const FrameResult& first = referenceRun()[0];
  EXPECT_EQ(first.status, TrackingStatus::FirstFrame);
  EXPECT_EQ(first.reason, "");
  EXPECT_TRUE(first.pose.isApprox(Eigen::Isometry3d::Identity(), 0.0));
  EXPECT_TRUE(first.motion.isApprox(Eigen::Isometry3d::Identity(), 0.0));
  EXPECT_TRUE(first.reference_changed);
  EXPECT_GT(first.counts.corners_left, 100);
  EXPECT_GT(first.counts.stereo_matches, 60);
  EXPECT_FALSE(first.ok());
}

/// @p frames views of a camera standing still: the ideal images with new sensor noise and gain
/// each time; returns the results.
std::vector<FrameResult> standStill(StereoOdometry& odometry, const cv::Mat& ideal_left, const cv::Mat& ideal_right,
                                    int frames, double first_stamp)
{
  const PhotometricParams& photometric = drive().options.photometric;
  std::vector<FrameResult> results;
  for (int k = 0; k < frames; ++k)
  {
    const cv::Mat left = applyPhotometric(ideal_left, photometric, 1000 + 2 * k);
    const cv::Mat right = applyPhotometric(ideal_right, photometric, 1001 + 2 * k);
    results.push_back(odometry.process(left, right, first_stamp + 0.1 * k));
  }
  return results;
}

TEST(StereoOdometry, StandingStillDoesNotDrift)
{
  // At the full 1241 x 376 px (only the first view is rendered at that size): 20 frames of a
  // camera standing still. Measured when the test was written: at most 0.46 mm and 0.0016 deg
  // from the first frame (480 x 160 px: 3 mm, 0.009 deg).
  const Drive& d = drive();
  StereoOdometry odometry(d.full_camera, StereoOdometryParams());
  const std::vector<FrameResult> still = standStill(odometry, d.full_ideal_left, d.full_ideal_right, 20, 0.0);
  ASSERT_EQ(still.front().status, TrackingStatus::FirstFrame);
  for (std::size_t k = 1; k < still.size(); ++k)
  {
    EXPECT_EQ(still[k].status, TrackingStatus::Ok) << "still frame " << k << ": " << still[k].reason;
    EXPECT_LT(translationDistance(still[k].pose, still.front().pose), 1e-3) << "still frame " << k;
    EXPECT_LT(rotationDistanceDeg(still[k].pose, still.front().pose), 0.01) << "still frame " << k;
    // The reference frame is kept: the estimate does not random-walk.
    EXPECT_FALSE(still[k].reference_changed) << "still frame " << k;
  }
}

TEST(StereoOdometry, SameStereoPairAgainGivesNoMotion)
{
  const Drive& d = drive();
  const cv::Mat left = applyPhotometric(d.full_ideal_left, d.options.photometric, 1000);
  const cv::Mat right = applyPhotometric(d.full_ideal_right, d.options.photometric, 1001);
  // Without sub-pixel refinement the four observations of every point are the same pixels: no
  // motion at all. With it, the parabola's asymmetry moves the reference positions a little
  // (measured: 0.047 mm, 0.0003 deg).
  StereoOdometryParams unrefined;
  unrefined.refinement.enabled = false;
  for (const StereoOdometryParams& params : { unrefined, StereoOdometryParams() })
  {
    StereoOdometry odometry(d.full_camera, params);
    const double tolerance_m = params.refinement.enabled ? 1e-4 : 1e-9;
    const double tolerance_deg = params.refinement.enabled ? 1e-3 : 1e-9;
    for (int k = 0; k < 5; ++k)
    {
      const FrameResult r = odometry.process(left, right, 0.1 * k);
      EXPECT_EQ(r.status, k == 0 ? TrackingStatus::FirstFrame : TrackingStatus::Ok) << k;
      EXPECT_LT(translationDistance(r.pose, Eigen::Isometry3d::Identity()), tolerance_m)
          << "frame " << k << ", refinement " << params.refinement.enabled;
      EXPECT_LT(rotationDistanceDeg(r.pose, Eigen::Isometry3d::Identity()), tolerance_deg)
          << "frame " << k << ", refinement " << params.refinement.enabled;
    }
  }
}

TEST(StereoOdometry, DrivesOffFromStandstill)
{
  // Ten frames standing at frame 0's place, then the drive from frame 1 on.
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  const std::vector<FrameResult> still = standStill(odometry, d.ideal_left, d.ideal_right, 10, -1.0);
  const Eigen::Isometry3d start = still.back().pose;
  EXPECT_LT(translationDistance(start, Eigen::Isometry3d::Identity()), 0.01);
  std::vector<FrameResult> moving;
  feed(odometry, 1, 15, &moving);
  for (std::size_t k = 0; k < moving.size(); ++k)
    EXPECT_EQ(moving[k].status, TrackingStatus::Ok) << "frame " << k + 1 << ": " << moving[k].reason;
  EXPECT_LT(translationDistance(moving.back().pose, d.ground_truth[14]), 0.02 * d.trajectory.path_length);
}

TEST(StereoOdometry, InvalidInputLeavesTheStateUntouched)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 10);
  const Eigen::Isometry3d pose_before = odometry.pose();
  ASSERT_TRUE(bitwiseEqual(pose_before, referenceRun()[9].pose));

  const cv::Mat& left = d.left[10];
  const cv::Mat& right = d.right[10];
  const double stamp = d.stamp(10);
  cv::Mat colour;
  cv::Mat channels[] = { left, left, left };
  cv::merge(channels, 3, colour);
  cv::Mat sixteen;
  right.convertTo(sixteen, CV_16U);
  const cv::Mat tiny(16, 16, CV_8U, cv::Scalar(100));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const struct
  {
    const char* what;
    cv::Mat left;
    cv::Mat right;
    double stamp;
  } cases[] = {
    { "empty left", cv::Mat(), right, stamp },
    { "empty right", left, cv::Mat(), stamp },
    { "colour left", colour, right, stamp },
    { "16-bit right", left, sixteen, stamp },
    { "size mismatch", left, right(cv::Rect(0, 0, right.cols - 8, right.rows)), stamp },
    { "too small", tiny, tiny, stamp },
    { "NaN stamp", left, right, nan },
    { "infinite stamp", left, right, inf },
    { "repeated stamp", left, right, d.stamp(9) },
  };
  for (const auto& c : cases)
  {
    const FrameResult r = odometry.process(c.left, c.right, c.stamp);
    EXPECT_EQ(r.status, TrackingStatus::InvalidInput) << c.what;
    EXPECT_NE(r.reason, "") << c.what;
    EXPECT_TRUE(bitwiseEqual(r.pose, pose_before)) << c.what;
    EXPECT_TRUE(bitwiseEqual(odometry.pose(), pose_before)) << c.what;
    EXPECT_FALSE(r.reference_changed) << c.what;
  }
  // The next good frames track exactly as if nothing had happened.
  std::vector<FrameResult> after;
  feed(odometry, 10, 14, &after);
  for (std::size_t k = 0; k < after.size(); ++k)
  {
    EXPECT_EQ(after[k].status, TrackingStatus::Ok) << "frame " << 10 + k;
    EXPECT_TRUE(bitwiseEqual(after[k].pose, referenceRun()[10 + k].pose)) << "frame " << 10 + k;
  }
}

TEST(StereoOdometry, InvalidInputOnTheFirstFrameDoesNotStart)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  EXPECT_EQ(odometry.process(cv::Mat(), d.right[0], 0.0).status, TrackingStatus::InvalidInput);
  // Not a repeated stamp: nothing was processed yet.
  EXPECT_EQ(odometry.process(d.left[0], d.right[0], 0.0).status, TrackingStatus::FirstFrame);
}

TEST(StereoOdometry, TimeGoingBackwardsResets)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 10);
  ASSERT_GT(translationDistance(odometry.pose(), Eigen::Isometry3d::Identity()), 1.0);

  // Frame 10 stamped earlier than frame 9: a looping bag.
  const FrameResult restart = odometry.process(d.left[10], d.right[10], d.stamp(9) - 5.0);
  EXPECT_EQ(restart.status, TrackingStatus::FirstFrame);
  EXPECT_NE(restart.reason.find("backwards"), std::string::npos) << restart.reason;
  EXPECT_TRUE(restart.pose.isApprox(Eigen::Isometry3d::Identity(), 0.0));
  EXPECT_TRUE(odometry.pose().isApprox(Eigen::Isometry3d::Identity(), 0.0));
  EXPECT_TRUE(restart.pose_covariance.isZero());

  // The following frames are tracked from frame 10 as the new origin.
  std::vector<FrameResult> after;
  for (int i = 11; i < 16; ++i)
    after.push_back(odometry.process(d.left[i], d.right[i], d.stamp(9) - 5.0 + (d.stamp(i) - d.stamp(10))));
  for (std::size_t k = 0; k < after.size(); ++k)
    EXPECT_EQ(after[k].status, TrackingStatus::Ok) << "frame " << 11 + k << ": " << after[k].reason;
  const Eigen::Isometry3d truth = d.ground_truth[10].inverse() * d.ground_truth[15];
  EXPECT_LT(translationDistance(after.back().pose, truth), 0.05) << "over " << truth.translation().norm() << " m";
  EXPECT_LT(rotationDistanceDeg(after.back().pose, truth), 0.2);
}

TEST(StereoOdometry, LostFrameUsesConstantVelocityAndRecovers)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  std::vector<FrameResult> before;
  feed(odometry, 0, 20, &before);
  const FrameResult& last_good = before.back();
  ASSERT_EQ(last_good.status, TrackingStatus::Ok);

  // Frame 20 arrives black (lens cap, tunnel): no corners.
  const cv::Mat black(d.left[20].size(), CV_8U, cv::Scalar(0));
  const FrameResult lost = odometry.process(black, black, d.stamp(20));
  EXPECT_EQ(lost.status, TrackingStatus::TooFewCorners);
  EXPECT_NE(lost.reason, "");
  EXPECT_FALSE(lost.ok());
  EXPECT_FALSE(lost.reference_changed) << "a frame without corners must not become the reference";
  // Large, finite covariance.
  EXPECT_TRUE(isCovariance(lost.motion_covariance));
  EXPECT_TRUE(lost.motion_covariance.isApprox(Covariance6d::Identity() * 1e3));
  EXPECT_TRUE(isCovariance(lost.pose_covariance));
  EXPECT_GE(lost.pose_covariance.diagonal().minCoeff(), 1e3);
  // Constant velocity: the last good motion again (equal time steps), and the pose moved on by it.
  const double dt_ratio = (d.stamp(20) - d.stamp(19)) / (d.stamp(19) - d.stamp(18));
  ASSERT_NEAR(dt_ratio, 1.0, 1e-9);
  EXPECT_LT(translationDistance(lost.motion, last_good.motion), 1e-9);
  EXPECT_LT(rotationDistanceDeg(lost.motion, last_good.motion), 1e-7);
  EXPECT_LT(translationDistance(lost.pose, last_good.pose * last_good.motion), 1e-9);
  // The predicted pose is not far from the truth either (constant speed over one frame).
  EXPECT_LT(translationDistance(lost.pose, d.ground_truth[20]), 0.3);

  // Frame 21 is good again: tracked against the last reference, close to the truth.
  const FrameResult recovered = odometry.process(d.left[21], d.right[21], d.stamp(21));
  EXPECT_EQ(recovered.status, TrackingStatus::Ok) << recovered.reason;
  EXPECT_TRUE(isCovariance(recovered.motion_covariance));
  EXPECT_LT(recovered.pose_covariance.diagonal().maxCoeff(), lost.pose_covariance.diagonal().maxCoeff());
  const double undisturbed = translationDistance(referenceRun()[21].pose, d.ground_truth[21]);
  EXPECT_LT(translationDistance(recovered.pose, d.ground_truth[21]), undisturbed + 0.05)
      << "undisturbed run: " << undisturbed << " m";
  EXPECT_LT(rotationDistanceDeg(recovered.pose, d.ground_truth[21]), 0.2);
  std::vector<FrameResult> after;
  feed(odometry, 22, 30, &after);
  for (std::size_t k = 0; k < after.size(); ++k)
    EXPECT_EQ(after[k].status, TrackingStatus::Ok) << "frame " << 22 + k << ": " << after[k].reason;
  EXPECT_LT(translationDistance(after.back().pose, d.ground_truth[29]), 0.02 * d.trajectory.path_length);
}

TEST(StereoOdometry, ResetStartsAgainAtIdentity)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 5);
  odometry.reset();
  EXPECT_TRUE(odometry.pose().isApprox(Eigen::Isometry3d::Identity(), 0.0));
  // A later stamp than before the reset is not required: everything was forgotten.
  const FrameResult first = odometry.process(d.left[5], d.right[5], d.stamp(1));
  EXPECT_EQ(first.status, TrackingStatus::FirstFrame);
  EXPECT_EQ(first.reason, "");
  EXPECT_TRUE(first.pose.isApprox(Eigen::Isometry3d::Identity(), 0.0));
  const FrameResult next = odometry.process(d.left[6], d.right[6], d.stamp(2));
  EXPECT_EQ(next.status, TrackingStatus::Ok);
  const Eigen::Isometry3d truth = d.ground_truth[5].inverse() * d.ground_truth[6];
  // The same as a fresh odometry started at frame 5 (first motion, no prediction): 0.055 m off
  // the truth on these small images (0.021 m with the 7x7 refinement patch before 2026-12-24).
  StereoOdometry fresh(d.options.camera, StereoOdometryParams());
  fresh.process(d.left[5], d.right[5], d.stamp(1));
  const FrameResult fresh_next = fresh.process(d.left[6], d.right[6], d.stamp(2));
  EXPECT_TRUE(bitwiseEqual(next.pose, fresh_next.pose));
  EXPECT_LT(translationDistance(next.pose, truth), 0.08);
}

TEST(StereoOdometry, SetPoseContinuesTrackingFromTheGivenPose)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 10);
  Eigen::Isometry3d given = Eigen::Isometry3d::Identity();
  given.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -1.0, 0.3).normalized()).toRotationMatrix();
  given.translation() = Eigen::Vector3d(100.0, -3.0, 42.0);
  odometry.setPose(given);
  EXPECT_TRUE(odometry.pose().isApprox(given, 1e-12));

  std::vector<FrameResult> after;
  feed(odometry, 10, 16, &after);
  const std::vector<FrameResult>& ref = referenceRun();
  for (std::size_t k = 0; k < after.size(); ++k)
  {
    EXPECT_EQ(after[k].status, TrackingStatus::Ok) << "frame " << 10 + k;
    // The same motion as without setPose, now starting from the given pose.
    const Eigen::Isometry3d expected = given * ref[9].pose.inverse() * ref[10 + k].pose;
    EXPECT_LT(translationDistance(after[k].pose, expected), 1e-6) << "frame " << 10 + k;
    EXPECT_LT(rotationDistanceDeg(after[k].pose, expected), 1e-6) << "frame " << 10 + k;
    EXPECT_LT(translationDistance(after[k].motion, ref[10 + k].motion), 1e-6) << "frame " << 10 + k;
  }
  // The pose covariance starts again from zero at the given pose.
  EXPECT_LT(after.front().pose_covariance.trace(), ref[10].pose_covariance.trace());
}

TEST(StereoOdometry, SetParamsKeepsThePoseAndRestartsTracking)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 8);
  const Eigen::Isometry3d pose = odometry.pose();

  StereoOdometryParams bad;
  bad.matcher.ratio = 0.0;
  EXPECT_THROW(odometry.setParams(bad), std::invalid_argument);
  EXPECT_EQ(odometry.params().matcher.ratio, StereoOdometryParams().matcher.ratio);

  StereoOdometryParams other;
  other.matcher.ratio = 0.85;
  odometry.setParams(other);
  EXPECT_EQ(odometry.params().matcher.ratio, 0.85);
  const FrameResult restart = odometry.process(d.left[8], d.right[8], d.stamp(8));
  EXPECT_EQ(restart.status, TrackingStatus::FirstFrame);
  EXPECT_TRUE(bitwiseEqual(restart.pose, pose));
  // Frame 8 restarted at frame 7's pose (the motion 7 -> 8 is not estimated); frame 9 moves on
  // from there by about the motion 8 -> 9.
  const FrameResult next = odometry.process(d.left[9], d.right[9], d.stamp(9));
  EXPECT_EQ(next.status, TrackingStatus::Ok);
  const Eigen::Isometry3d expected = pose * referenceRun()[8].pose.inverse() * referenceRun()[9].pose;
  // Measured 0.026 m (no motion prediction for the restart's first motion; 0.02 held with the 7x7
  // refinement patch before 2026-12-24).
  EXPECT_LT(translationDistance(next.pose, expected), 0.04);
}

TEST(StereoOdometry, SetCameraResetsOnlyWhenItChanges)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 6);
  odometry.setCamera(d.options.camera);  // unchanged: tracking goes on
  EXPECT_EQ(odometry.process(d.left[6], d.right[6], d.stamp(6)).status, TrackingStatus::Ok);

  StereoCamera bad = d.options.camera;
  bad.baseline = -1.0;
  EXPECT_THROW(odometry.setCamera(bad), std::invalid_argument);

  StereoCamera other = d.options.camera;
  other.fx += 1.0;
  odometry.setCamera(other);
  EXPECT_EQ(odometry.camera().fx, other.fx);
  EXPECT_EQ(odometry.process(d.left[7], d.right[7], d.stamp(7)).status, TrackingStatus::FirstFrame);
}

TEST(StereoOdometry, ConstructorRejectsBadCameraAndParameters)
{
  StereoCamera camera = drive().options.camera;
  camera.fx = 0.0;
  EXPECT_THROW(StereoOdometry(camera, StereoOdometryParams()), std::invalid_argument);
  StereoOdometryParams params;
  params.odometry.min_matches = 2;
  EXPECT_THROW(StereoOdometry(drive().options.camera, params), std::invalid_argument);
  params = StereoOdometryParams();
  params.estimator.min_inliers = params.odometry.min_matches + 1;
  try
  {
    StereoOdometry odometry(drive().options.camera, params);
    ADD_FAILURE() << "no exception";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("odometry/min_matches"), std::string::npos) << e.what();
  }
}

TEST(TrackingStatus, Names)
{
  EXPECT_STREQ(toString(TrackingStatus::Ok), "ok");
  EXPECT_STREQ(toString(TrackingStatus::FirstFrame), "first_frame");
  EXPECT_STREQ(toString(TrackingStatus::InvalidInput), "invalid_input");
  EXPECT_STREQ(toString(TrackingStatus::TooFewCorners), "too_few_corners");
  EXPECT_STREQ(toString(TrackingStatus::TooFewMatches), "too_few_matches");
  EXPECT_STREQ(toString(TrackingStatus::RansacFailed), "ransac_failed");
  EXPECT_STREQ(toString(TrackingStatus::NotConverged), "not_converged");
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
