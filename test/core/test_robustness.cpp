// Failure behaviour of StereoOdometry (issue 6): every bad image, bad stamp and texture loss gets a
// defined status and reason, never a crash, never a NaN in the pose or its covariance, and the
// pose moves on failed frames only by the documented constant-velocity rule; good frames recover.
// Also: every parameter has a range check whose message names it (data-driven).
//
// The frames are a short synthetic drive rendered in memory at 480 x 160 px (dataset layer).

#include "msd_vo/core/parameters.h"
#include "msd_vo/core/stereo_odometry.h"

#include "msd_vo/dataset/synthetic_sequence.h"
#include "msd_vo/dataset/yaml_config.h"
#include "msd_vo/sim/scenarios.h"

#include "invalid_parameters.h"
#include "pose_comparison.h"
#include "synthetic_drive.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <regex>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{

const double kFailureVariance = OdometryParams().failure_variance;

/// 40 frames (see SyntheticDrive).
struct Drive : SyntheticDrive
{
  Drive() : SyntheticDrive(40)
  {
  }
};

const Drive& drive()
{
  static const Drive d;
  return d;
}

/// The undisturbed run with the default parameters, computed once.
const std::vector<FrameResult>& referenceRun()
{
  static const std::vector<FrameResult> results = drive().run();
  return results;
}

void feed(StereoOdometry& odometry, int first, int last, std::vector<FrameResult>* results = nullptr)
{
  drive().feed(odometry, first, last, results);
}

/// No NaN or infinity anywhere a user reads a number, and a proper rotation.
::testing::AssertionResult isSane(const FrameResult& r)
{
  if (!r.pose.matrix().allFinite() || !r.motion.matrix().allFinite())
    return ::testing::AssertionFailure() << "pose or motion not finite";
  if (!r.pose_covariance.allFinite() || !r.motion_covariance.allFinite())
    return ::testing::AssertionFailure() << "covariance not finite";
  const Eigen::Matrix3d should_be_identity = r.pose.linear().transpose() * r.pose.linear();
  if (!should_be_identity.isApprox(Eigen::Matrix3d::Identity(), 1e-9))
    return ::testing::AssertionFailure() << "pose rotation is not orthonormal";
  if (!std::isfinite(r.disparity_offset_px))
    return ::testing::AssertionFailure() << "disparity offset not finite";
  return ::testing::AssertionSuccess();
}

bool isTrackingFailure(TrackingStatus s)
{
  return s == TrackingStatus::TooFewCorners || s == TrackingStatus::TooFewMatches ||
         s == TrackingStatus::RansacFailed || s == TrackingStatus::NotConverged;
}

cv::Mat noiseImage(cv::Size size, std::uint32_t seed)
{
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> grey(0, 255);
  cv::Mat image(size, CV_8UC1);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      image.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(grey(random));
  return image;
}

/// @p image moved down by @p rows (the top rows repeat the first): an unrectified pair.
cv::Mat shiftedDown(const cv::Mat& image, int rows)
{
  cv::Mat out;
  cv::copyMakeBorder(image(cv::Rect(0, 0, image.cols, image.rows - rows)), out, rows, 0, 0, 0, cv::BORDER_REPLICATE);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Input the odometry rejects: InvalidInput, state untouched

TEST(Robustness, RejectedImagesAndStampsLeaveTheStateUntouched)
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
  cv::cvtColor(left, colour, cv::COLOR_GRAY2BGR);
  cv::Mat sixteen;
  cv::Mat floating;
  right.convertTo(sixteen, CV_16U, 256.0);
  right.convertTo(floating, CV_32F);
  const int largest_patch = StereoOdometryParams().descriptor.patch_sizes.back();
  const cv::Mat one(1, 1, CV_8UC1, cv::Scalar(128));
  const cv::Mat just_too_small = left(cv::Rect(0, 0, largest_patch - 1, largest_patch - 1));
  const cv::Mat narrow = left(cv::Rect(0, 0, largest_patch - 1, left.rows));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const struct
  {
    const char* what;
    cv::Mat left;
    cv::Mat right;
    double stamp;
    const char* reason;  // part of the expected reason
  } cases[] = {
    { "both empty", cv::Mat(), cv::Mat(), stamp, "empty" },
    { "empty left", cv::Mat(), right, stamp, "left image is empty" },
    { "empty right", left, cv::Mat(), stamp, "right image is empty" },
    { "1x1", one, one, stamp, "too small" },
    { "smaller than the largest patch", just_too_small, just_too_small, stamp, "too small" },
    { "narrower than the largest patch", narrow, narrow, stamp, "too small" },
    { "left/right sizes differ", left, right(cv::Rect(0, 0, right.cols - 1, right.rows)), stamp, "differ in size" },
    { "left/right sizes differ (rows)", left(cv::Rect(0, 0, left.cols, left.rows - 1)), right, stamp,
      "differ in size" },
    { "CV_8UC3", colour, colour, stamp, "not 8-bit grey" },
    { "CV_16U right", left, sixteen, stamp, "right image is not 8-bit grey" },
    { "CV_32F", floating, floating, stamp, "not 8-bit grey" },
    { "NaN stamp", left, right, nan, "not finite" },
    { "+inf stamp", left, right, inf, "not finite" },
    { "-inf stamp", left, right, -inf, "not finite" },
    { "duplicate stamp", left, right, d.stamp(9), "repeats" },
  };
  for (const auto& c : cases)
  {
    const FrameResult r = odometry.process(c.left, c.right, c.stamp);
    EXPECT_EQ(r.status, TrackingStatus::InvalidInput) << c.what << ": " << r.reason;
    EXPECT_NE(r.reason.find(c.reason), std::string::npos) << c.what << ": " << r.reason;
    EXPECT_TRUE(bitwiseEqual(r.pose, pose_before)) << c.what;
    EXPECT_TRUE(bitwiseEqual(odometry.pose(), pose_before)) << c.what;
    EXPECT_FALSE(r.reference_changed) << c.what;
    EXPECT_TRUE(r.motion.isApprox(Eigen::Isometry3d::Identity(), 0.0)) << c.what;
    EXPECT_TRUE(r.motion_covariance.isApprox(Covariance6d::Identity() * kFailureVariance)) << c.what;
    EXPECT_TRUE(isSane(r)) << c.what;
  }
  // Afterwards the odometry goes on bit for bit as if those frames had never come.
  std::vector<FrameResult> after;
  feed(odometry, 10, 14, &after);
  for (std::size_t k = 0; k < after.size(); ++k)
  {
    EXPECT_EQ(after[k].status, TrackingStatus::Ok) << "frame " << 10 + k << ": " << after[k].reason;
    EXPECT_TRUE(bitwiseEqual(after[k].pose, referenceRun()[10 + k].pose)) << "frame " << 10 + k;
  }
}

TEST(Robustness, ImagesJustLargeEnoughAreAccepted)
{
  // The smallest accepted side is the largest descriptor patch plus the gradient border; one
  // pixel less is rejected, and the smallest accepted image is processed without tracking.
  const Drive& d = drive();
  const int largest_patch = StereoOdometryParams().descriptor.patch_sizes.back();
  StereoOdometry probe(d.options.camera, StereoOdometryParams());
  int side = largest_patch;
  double stamp = 0.0;
  while (side < 64 && probe.process(d.left[0](cv::Rect(200, 60, side, side)), d.right[0](cv::Rect(200, 60, side, side)),
                                    stamp += 0.1).status == TrackingStatus::InvalidInput)
    ++side;
  std::cout << "[          ] smallest accepted image: " << side << " x " << side << " px\n";
  ASSERT_LT(side, 64);
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  const cv::Rect smaller(200, 60, side - 1, side);
  EXPECT_EQ(odometry.process(d.left[0](smaller), d.right[0](smaller), 0.0).status, TrackingStatus::InvalidInput);
  for (int i = 0; i < 3; ++i)
  {
    const cv::Rect roi(200, 60, side, side);
    const FrameResult r = odometry.process(d.left[i](roi), d.right[i](roi), d.stamp(i));
    EXPECT_NE(r.status, TrackingStatus::InvalidInput) << r.reason;
    EXPECT_NE(r.status, TrackingStatus::Ok) << "no room for 20 corners";
    EXPECT_TRUE(isSane(r));
  }
}

TEST(Robustness, NonContinuousImagesTrackLikeCopies)
{
  // Views into larger buffers (ROIs, padded rows) are valid input.
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  for (int i = 0; i < 6; ++i)
  {
    cv::Mat padded_left;
    cv::Mat padded_right;
    cv::copyMakeBorder(d.left[i], padded_left, 3, 5, 7, 9, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::copyMakeBorder(d.right[i], padded_right, 3, 5, 7, 9, cv::BORDER_CONSTANT, cv::Scalar(0));
    const cv::Rect roi(7, 3, d.left[i].cols, d.left[i].rows);
    ASSERT_FALSE(padded_left(roi).isContinuous());
    const FrameResult r = odometry.process(padded_left(roi), padded_right(roi), d.stamp(i));
    EXPECT_TRUE(bitwiseEqual(r.pose, referenceRun()[i].pose)) << "frame " << i;
  }
}

// ---------------------------------------------------------------------------------------------
// Valid input without usable content: a tracking failure, constant velocity, recovery

/// Feeds frames 0..9, then @p bad_left / @p bad_right stamped as frame 10, then frames 11..19:
/// checks the failure rule on the bad frame and the recovery after it.
void expectFailureAndRecovery(const char* what, const cv::Mat& bad_left, const cv::Mat& bad_right)
{
  SCOPED_TRACE(what);
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  std::vector<FrameResult> before;
  feed(odometry, 0, 10, &before);
  ASSERT_EQ(before.back().status, TrackingStatus::Ok);

  const FrameResult bad = odometry.process(bad_left, bad_right, d.stamp(10));
  std::cout << "[          ] " << what << ": " << toString(bad.status) << " (" << bad.reason << "), corners "
            << bad.counts.corners_left << "/" << bad.counts.corners_right << ", stereo " << bad.counts.stereo_matches
            << ", circular " << bad.counts.circular_matches << ", inliers " << bad.counts.inliers << "\n";
  EXPECT_TRUE(isTrackingFailure(bad.status)) << toString(bad.status) << ": " << bad.reason;
  EXPECT_NE(bad.reason, "");
  EXPECT_TRUE(isSane(bad));
  EXPECT_TRUE(bad.motion_covariance.isApprox(Covariance6d::Identity() * kFailureVariance));
  EXPECT_GE(bad.pose_covariance.diagonal().minCoeff(), kFailureVariance);
  // Constant velocity: the last good motion again (equal time steps), nothing else.
  EXPECT_LT(translationDistance(bad.motion, before.back().motion), 1e-9);
  EXPECT_LT(rotationDistanceDeg(bad.motion, before.back().motion), 1e-7);
  EXPECT_LT(translationDistance(bad.pose, before.back().pose * before.back().motion), 1e-9);

  std::vector<FrameResult> after;
  feed(odometry, 11, 20, &after);
  EXPECT_EQ(after.front().status, TrackingStatus::Ok) << "first good frame: " << after.front().reason;
  for (const FrameResult& r : after)
    EXPECT_TRUE(isSane(r));
  int ok = 0;
  for (const FrameResult& r : after)
    ok += r.ok() ? 1 : 0;
  EXPECT_EQ(ok, static_cast<int>(after.size()));
  const double undisturbed = translationDistance(referenceRun()[19].pose, d.ground_truth[19]);
  EXPECT_LT(translationDistance(after.back().pose, d.ground_truth[19]), undisturbed + 0.1)
      << "undisturbed run: " << undisturbed << " m";
}

TEST(Robustness, AllBlackFrameFailsAndRecovers)
{
  const cv::Mat black(drive().left[10].size(), CV_8UC1, cv::Scalar(0));
  expectFailureAndRecovery("all black", black, black);
}

TEST(Robustness, AllWhiteFrameFailsAndRecovers)
{
  const cv::Mat white(drive().left[10].size(), CV_8UC1, cv::Scalar(255));
  expectFailureAndRecovery("all white (saturated)", white, white);
}

TEST(Robustness, PureNoiseFrameFailsAndRecovers)
{
  const cv::Size size = drive().left[10].size();
  expectFailureAndRecovery("pure noise", noiseImage(size, 1), noiseImage(size, 2));
}

TEST(Robustness, UnrectifiedPairFailsAndRecovers)
{
  // The right image 20 px lower than the left: no stereo match stays on its row.
  expectFailureAndRecovery("right image 20 px lower", drive().left[10], shiftedDown(drive().right[10], 20));
}

TEST(Robustness, OneCameraBlackFailsAndRecovers)
{
  const cv::Mat black(drive().left[10].size(), CV_8UC1, cv::Scalar(0));
  expectFailureAndRecovery("right camera black", drive().left[10], black);
}

// ---------------------------------------------------------------------------------------------
// Texture loss: a stretch of black frames in the middle of the drive

/// The whole drive through a new odometry, frames [first_black, first_black + black_frames) black.
std::vector<FrameResult> runWithBlackFrames(int first_black, int black_frames)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  std::vector<FrameResult> results;
  feed(odometry, 0, first_black, &results);
  const cv::Mat black(d.left[0].size(), CV_8UC1, cv::Scalar(0));
  for (int i = first_black; i < first_black + black_frames; ++i)
    results.push_back(odometry.process(black, black, d.stamp(i)));
  feed(odometry, first_black + black_frames, d.options.frames, &results);
  return results;
}

TEST(Robustness, TextureLossFlagsLostTrackingDoesNotJumpAndResumes)
{
  const Drive& d = drive();
  constexpr int kFirstBlack = 15;
  constexpr int kBlackFrames = 5;  // 0.5 s
  const std::vector<FrameResult> results = runWithBlackFrames(kFirstBlack, kBlackFrames);

  const FrameResult& last_good = results[kFirstBlack - 1];
  ASSERT_EQ(last_good.status, TrackingStatus::Ok);
  std::cout << "[          ] texture loss, frames " << kFirstBlack << ".." << kFirstBlack + kBlackFrames - 1
            << " black (position error vs ground truth [m], status):\n";
  for (int i = kFirstBlack - 2; i < kFirstBlack + kBlackFrames + 3; ++i)
    std::cout << "[          ]   frame " << i << ": " << translationDistance(results[i].pose, d.ground_truth[i])
              << " m, " << toString(results[i].status) << ", pose sigma "
              << std::sqrt(results[i].pose_covariance(0, 0)) << " m\n";

  for (int k = 0; k < kBlackFrames; ++k)
  {
    const FrameResult& r = results[kFirstBlack + k];
    SCOPED_TRACE("black frame " + std::to_string(kFirstBlack + k));
    EXPECT_EQ(r.status, TrackingStatus::TooFewCorners) << r.reason;
    EXPECT_FALSE(r.reference_changed);
    EXPECT_TRUE(isSane(r));
    // Lost tracking: the motion covariance is the failure variance, the pose covariance grows by it.
    EXPECT_TRUE(r.motion_covariance.isApprox(Covariance6d::Identity() * kFailureVariance));
    EXPECT_NEAR(r.pose_covariance(0, 0), last_good.pose_covariance(0, 0) + (k + 1) * kFailureVariance,
                1e-6 * kFailureVariance);
    // No jump: the pose coasts on with the last good motion, frame after frame.
    EXPECT_LT(translationDistance(r.motion, last_good.motion), 1e-9);
    const FrameResult& previous = results[kFirstBlack + k - 1];
    EXPECT_LT(translationDistance(r.pose, previous.pose * last_good.motion), 1e-9);
    // At roughly constant speed this stays close to the truth (0.5 s of coasting).
    EXPECT_LT(translationDistance(r.pose, d.ground_truth[kFirstBlack + k]), 0.5);
  }
  // Resumes on the first good frame: matched against the last good reference, 6 frames back.
  const FrameResult& resumed = results[kFirstBlack + kBlackFrames];
  EXPECT_EQ(resumed.status, TrackingStatus::Ok) << resumed.reason;
  EXPECT_TRUE(isSane(resumed));
  EXPECT_LT(resumed.pose_covariance(0, 0), last_good.pose_covariance(0, 0) + kFailureVariance)
      << "back to the covariance of the reference plus one good motion";
  for (std::size_t i = kFirstBlack + kBlackFrames; i < results.size(); ++i)
  {
    EXPECT_EQ(results[i].status, TrackingStatus::Ok) << "frame " << i << ": " << results[i].reason;
    EXPECT_TRUE(isSane(results[i]));
  }
  // The gap costs little accuracy: at the end, about as good as without it.
  const int last = d.options.frames - 1;
  const double undisturbed = translationDistance(referenceRun()[last].pose, d.ground_truth[last]);
  const double disturbed = translationDistance(results[last].pose, d.ground_truth[last]);
  std::cout << "[          ] final position error " << disturbed << " m (undisturbed " << undisturbed << " m, path "
            << d.trajectory.path_length << " m)\n";
  EXPECT_LT(disturbed, undisturbed + 0.1);
  EXPECT_LT(rotationDistanceDeg(results[last].pose, d.ground_truth[last]), 0.5);
}

TEST(Robustness, LongTextureLossRestartsFromTheFirstGoodFrame)
{
  // 2 s of black frames (about 20 m of driving): the pose coasts at the last velocity; the first
  // good frame is too far from the old reference to match, so it fails but becomes the reference
  // (it has plenty of stereo matches), and the frame after it tracks again.
  const Drive& d = drive();
  constexpr int kFirstBlack = 10;
  constexpr int kBlackFrames = 20;
  const std::vector<FrameResult> results = runWithBlackFrames(kFirstBlack, kBlackFrames);

  const FrameResult& last_good = results[kFirstBlack - 1];
  for (int i = kFirstBlack; i < kFirstBlack + kBlackFrames; ++i)
  {
    EXPECT_EQ(results[i].status, TrackingStatus::TooFewCorners) << "frame " << i;
    EXPECT_TRUE(isSane(results[i])) << "frame " << i;
    EXPECT_LT(translationDistance(results[i].motion, last_good.motion), 1e-9) << "frame " << i;
  }
  const int first_good = kFirstBlack + kBlackFrames;
  const FrameResult& restart = results[first_good];
  std::cout << "[          ] after " << kBlackFrames << " black frames: " << toString(restart.status) << " ("
            << restart.reason << "), reference_changed " << restart.reference_changed << "; coasted position error "
            << translationDistance(results[first_good - 1].pose, d.ground_truth[first_good - 1]) << " m\n";
  EXPECT_TRUE(isSane(restart));
  if (!restart.ok())
  {
    EXPECT_TRUE(isTrackingFailure(restart.status));
    EXPECT_TRUE(restart.reference_changed) << "a good frame that fails must become the new reference";
  }
  for (std::size_t i = first_good + 1; i < results.size(); ++i)
  {
    EXPECT_EQ(results[i].status, TrackingStatus::Ok) << "frame " << i << ": " << results[i].reason;
    EXPECT_TRUE(isSane(results[i]));
    // Tracked again: the frame-to-frame motion is the true one (no jump; the car drives about 1 m
    // a frame). Measured: worst 0.060 m (frame 35) on these 480 x 160 px images.
    const Eigen::Isometry3d truth = d.ground_truth[i - 1].inverse() * d.ground_truth[i];
    EXPECT_LT(translationDistance(results[i].motion, truth), 0.1) << "frame " << i;
  }
}

// ---------------------------------------------------------------------------------------------
// Stamps

TEST(Robustness, DuplicateStampsAreRejectedAndTheFrameCanComeAgain)
{
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 5);
  // The same pair again, and another pair with the same stamp: both rejected.
  EXPECT_EQ(odometry.process(d.left[4], d.right[4], d.stamp(4)).status, TrackingStatus::InvalidInput);
  EXPECT_EQ(odometry.process(d.left[5], d.right[5], d.stamp(4)).status, TrackingStatus::InvalidInput);
  std::vector<FrameResult> after;
  feed(odometry, 5, 8, &after);
  for (std::size_t k = 0; k < after.size(); ++k)
    EXPECT_TRUE(bitwiseEqual(after[k].pose, referenceRun()[5 + k].pose)) << "frame " << 5 + k;
}

TEST(Robustness, GapOfSecondsIsBoundedAndRecovers)
{
  // The stream stops for 3 s and resumes with the next frame: the prediction of the missing time
  // is clamped to 3 frame steps of the last motion, the frame still tracks (its matches decide),
  // and the estimated motion is the true one, not the extrapolated one.
  const Drive& d = drive();
  StereoOdometry odometry(d.options.camera, StereoOdometryParams());
  feed(odometry, 0, 10);
  const double gap = 3.0;
  std::vector<FrameResult> after;
  for (int i = 10; i < 20; ++i)
    after.push_back(odometry.process(d.left[i], d.right[i], d.stamp(i) + gap));
  for (std::size_t k = 0; k < after.size(); ++k)
  {
    EXPECT_TRUE(isSane(after[k]));
    EXPECT_NE(after[k].status, TrackingStatus::InvalidInput);
  }
  std::cout << "[          ] after a 3 s gap: " << toString(after[0].status) << " (" << after[0].reason
            << "), then " << toString(after[1].status) << "\n";
  int ok = 0;
  for (std::size_t k = 1; k < after.size(); ++k)
    ok += after[k].ok() ? 1 : 0;
  EXPECT_EQ(ok, static_cast<int>(after.size()) - 1) << "the frames after the first must track";
  if (after[0].ok())
  {
    const Eigen::Isometry3d truth = d.ground_truth[9].inverse() * d.ground_truth[10];
    EXPECT_LT(translationDistance(after[0].motion, truth), 0.05);
  }
  else
  {
    // Failed: the extrapolation is bounded by 3 steps of the last motion.
    EXPECT_LT(after[0].motion.translation().norm(), 3.01 * referenceRun()[9].motion.translation().norm());
  }
  EXPECT_LT(translationDistance(after.back().pose, d.ground_truth[19]),
            translationDistance(referenceRun()[19].pose, d.ground_truth[19]) + 0.5);
}

TEST(Robustness, HugeAndNegativeStampsWork)
{
  // Stamps are only compared and subtracted: a Unix time in ns-resolution doubles or negative
  // times are as good as small positive ones.
  const Drive& d = drive();
  for (const double offset : { 1.7e9, -1.0e4 })
  {
    StereoOdometry odometry(d.options.camera, StereoOdometryParams());
    std::vector<FrameResult> results;
    for (int i = 0; i < 8; ++i)
      results.push_back(odometry.process(d.left[i], d.right[i], offset + d.stamp(i)));
    for (int i = 1; i < 8; ++i)
    {
      EXPECT_EQ(results[i].status, TrackingStatus::Ok) << "offset " << offset << ", frame " << i;
      EXPECT_LT(translationDistance(results[i].pose, referenceRun()[i].pose), 1e-3) << "offset " << offset;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Very large frames

TEST(Robustness, FourKFramesTrack)
{
  // 3840 x 2160 px: the same drive rendered with the default camera scaled to that width (fx =
  // fy = 2224 px), plus the default photometric effects. Two frames only: rendering 4K is slow.
  const Drive& d = drive();
  const cv::Size size(3840, 2160);
  const double scale = static_cast<double>(size.width) / 1241.0;
  StereoCamera camera = SyntheticSequenceOptions::kittiCamera();
  camera.fx *= scale;
  camera.fy *= scale;
  camera.cx = 0.5 * (size.width - 1);
  camera.cy = 0.5 * (size.height - 1);
  StereoOdometry odometry(camera, StereoOdometryParams());
  std::vector<FrameResult> results;
  for (int i = 0; i < 2; ++i)
  {
    const Eigen::Isometry3d& T_world_left = d.trajectory.T_world_left[i];
    const Eigen::Isometry3d T_world_right = T_world_left * Eigen::Translation3d(camera.baseline, 0.0, 0.0);
    const cv::Mat left = applyPhotometric(d.world->renderView(camera, T_world_left, size), d.options.photometric, 2 * i);
    const cv::Mat right =
        applyPhotometric(d.world->renderView(camera, T_world_right, size), d.options.photometric, 2 * i + 1);
    results.push_back(odometry.process(left, right, d.stamp(i)));
    std::cout << "[          ] 4K frame " << i << ": " << toString(results.back().status) << ", "
              << results.back().counts.corners_left << " corners, " << results.back().counts.inliers << " inliers, "
              << results.back().times.total_ms << " ms\n";
  }
  EXPECT_EQ(results[0].status, TrackingStatus::FirstFrame);
  for (std::size_t i = 1; i < results.size(); ++i)
  {
    EXPECT_EQ(results[i].status, TrackingStatus::Ok) << "frame " << i << ": " << results[i].reason;
    EXPECT_TRUE(isSane(results[i]));
  }
  EXPECT_LT(translationDistance(results.back().pose, d.ground_truth[results.size() - 1]), 0.05)
      << "over " << d.ground_truth[results.size() - 1].translation().norm() << " m";
}

// Cars driving through the view (the traffic scenario, issue 12) are outliers to the motion of the
// rig: relative to the town an oncoming car moves 1-2 m a frame and a car ahead 0.3-0.6 m, so a
// frame estimated from their features would be off by that much. 110 frames at 640 x 200 px: cars
// ahead, an oncoming stream and two crossing the first corner. (The cars hide part of the town:
// the worst frame is 47 mm off here, 23 mm on the same street without traffic.)
TEST(Robustness, MovingCarsAreOutliersToTheMotion)
{
  const SyntheticDrive d(110, 640, 200,
                         [](const SyntheticSequenceOptions& o) { return makeScenarioTrajectory("traffic", o); });
  ASSERT_FALSE(d.trajectory.traffic.empty());
  const std::vector<FrameResult> results = d.run();
  double worst_translation = 0.0;
  double worst_rotation = 0.0;
  for (std::size_t i = 1; i < results.size(); ++i)
  {
    ASSERT_EQ(results[i].status, TrackingStatus::Ok) << "frame " << i << ": " << results[i].reason;
    const Eigen::Isometry3d truth = d.ground_truth[i - 1].inverse() * d.ground_truth[i];
    worst_translation = std::max(worst_translation, translationDistance(results[i].motion, truth));
    worst_rotation = std::max(worst_rotation, rotationDistanceDeg(results[i].motion, truth));
  }
  std::cout << "worst frame: " << worst_translation * 1000.0 << " mm, " << worst_rotation << " deg\n";
  EXPECT_LT(worst_translation, 0.1);
  EXPECT_LT(worst_rotation, 0.3);
}

// A box truck crossing just in front (`make_synthetic_sequence --scenario truck`, frames 85-129 of
// its 1241 x 376 px drive) hides the town but for a few far points at the image side, and a point
// on the truck then carries the whole translation: the frame is unverifiable_motion
// (estimator/max_point_information_share), its rotation is measured from the far points and its
// translation predicted. Without the check, the estimate follows the truck (217 mm off).
TEST(Robustness, ATruckFillingTheViewGivesUnverifiableFramesNotAJump)
{
  constexpr int kFirst = 85;
  constexpr int kLast = 130;
  const SyntheticDrive d(SyntheticSequenceOptions(),
                         [](const SyntheticSequenceOptions& o) { return makeScenarioTrajectory("truck", o); }, kFirst,
                         kLast);
  ASSERT_EQ(d.trajectory.traffic.size(), 1U);
  const auto worstFrame = [&](const StereoOdometryParams& params, int* unverifiable) {
    StereoOdometry odometry(d.options.camera, params);
    std::vector<FrameResult> results;
    d.feed(odometry, kFirst, kLast, &results);
    EXPECT_EQ(results[0].status, TrackingStatus::FirstFrame);
    double worst = 0.0;
    *unverifiable = 0;
    for (std::size_t k = 1; k < results.size(); ++k)
    {
      const std::size_t i = kFirst + k;
      EXPECT_TRUE(isSane(results[k])) << "frame " << i;
      const Eigen::Isometry3d truth = d.ground_truth[i - 1].inverse() * d.ground_truth[i];
      worst = std::max(worst, translationDistance(results[k].motion, truth));
      if (results[k].ok())
      {
        EXPECT_LE(results[k].point_share, params.estimator.max_point_information_share) << "frame " << i;
      }
      if (results[k].status == TrackingStatus::UnverifiableMotion)
      {
        ++*unverifiable;
        EXPECT_GT(results[k].point_share, params.estimator.max_point_information_share) << "frame " << i;
        EXPECT_NE(results[k].reason.find("the rotation is measured from the other points"), std::string::npos)
            << results[k].reason;
        EXPECT_EQ(results[k].motion_covariance(0, 0), params.odometry.failure_variance);
        EXPECT_LT(results[k].motion_covariance(5, 5), 1e-4) << "the rotation is measured";
      }
    }
    return worst;
  };
  int unverifiable = 0;
  const double checked = worstFrame(StereoOdometryParams(), &unverifiable);
  StereoOdometryParams unchecked_params;
  unchecked_params.estimator.max_point_information_share = 1.0;
  int unverifiable_unchecked = 0;
  const double unchecked = worstFrame(unchecked_params, &unverifiable_unchecked);
  std::cout << "[          ] worst frame " << checked * 1000.0 << " mm with " << unverifiable
            << " unverifiable frames, " << unchecked * 1000.0 << " mm without the check\n";
  EXPECT_GE(unverifiable, 1);
  EXPECT_EQ(unverifiable_unchecked, 0);
  EXPECT_GT(unchecked, 0.15) << "the truck no longer misleads the estimate: the test shows nothing";
  EXPECT_LT(checked, 0.06);
}

// ---------------------------------------------------------------------------------------------
// Parameters: every one has a range check whose message names it

/// The C++ type behind each parameter name (the YAML loader parses the values).
class TypeCollector : public ParameterVisitor
{
public:
  // No `override`: the visitor may gain overloads (e.g. strings) that this test need not know.
  void visit(const std::string& name, bool&, const char*)
  {
    types[name] = "bool";
  }
  void visit(const std::string& name, int&, const char*)
  {
    types[name] = "int";
  }
  void visit(const std::string& name, unsigned int&, const char*)
  {
    types[name] = "unsigned";
  }
  void visit(const std::string& name, double&, const char*)
  {
    types[name] = "double";
  }
  void visit(const std::string& name, std::vector<int>&, const char*)
  {
    types[name] = "list";
  }
  void visit(const std::string& name, std::string&, const char*)
  {
    types[name] = "string";
  }
  std::map<std::string, std::string> types;
};

TEST(ParameterValidation, EveryParameterHasATableRow)
{
  const auto& table = test::invalidParameterValues();
  for (const std::string& name : parameterNames())
    EXPECT_EQ(table.count(name), 1U) << name << ": add its invalid values to test/core/invalid_parameters.h";
  EXPECT_EQ(StereoOdometryParams().validate(), "") << "the defaults must be valid";
}

TEST(ParameterValidation, EveryInvalidValueIsRejectedNamingTheParameter)
{
  StereoOdometryParams defaults;
  TypeCollector collector;
  visitParameters(defaults, collector);
  const auto& table = test::invalidParameterValues();
  // "section/name = value: must ..." (a list element may be named "section/name[i]").
  // A name from a fixed list may say so instead: "descriptor/type 'x' is not one of msd, ...".
  const std::regex format(R"(^[a-z_]+/[a-z_]+(\[[0-9]+\])? = [^:]*: .*must.*)");
  const std::regex choice(R"(^[a-z_]+/[a-z_]+ '[^']*' is not one of .+)");
  int checked = 0;
  for (const std::string& name : parameterNames())
  {
    const auto row = table.find(name);
    if (row == table.end())
      continue;  // reported by EveryParameterHasATableRow
    std::vector<std::string> values = row->second;
    if (collector.types[name] == "double")
    {
      values.push_back(".nan");
      values.push_back(".inf");
      values.push_back("-.inf");
    }
    for (const std::string& value : values)
    {
      const std::string assignment = name + "=" + value;
      StereoOdometryParams params;
      try
      {
        applyParameterOverrides({ assignment }, params);
      }
      catch (const std::runtime_error& e)
      {
        ADD_FAILURE() << assignment << ": the loader rejected it (" << e.what() << "), validate() never saw it";
        continue;
      }
      const std::string why = params.validate();
      EXPECT_NE(why.find(name), std::string::npos) << assignment << " -> '" << why << "'";
      EXPECT_TRUE(std::regex_match(why, format) || std::regex_match(why, choice))
          << assignment << " -> '" << why << "'";
      try
      {
        StereoOdometry odometry(StereoCamera{ 700.0, 700.0, 320.0, 240.0, 0.5 }, params);
        ADD_FAILURE() << assignment << ": the constructor accepted it";
      }
      catch (const std::invalid_argument& e)
      {
        EXPECT_EQ(std::string(e.what()), why) << assignment;
      }
      ++checked;
    }
  }
  std::cout << "[          ] " << checked << " invalid values of " << parameterNames().size() << " parameters\n";
  EXPECT_GT(checked, 80);
}

TEST(ParameterValidation, BoundaryValuesAreAccepted)
{
  // The ends of the documented ranges are valid: the checks are not off by one.
  const std::vector<std::vector<std::string>> valid = {
    { "detector/fast_threshold=1", "detector/fast_threshold_low=1" },
    { "detector/fast_threshold=254" },
    { "detector/fast_threshold_low=30" },
    { "detector/min_corners_per_cell=7" },
    { "matcher/knn=2" },
    { "matcher/ratio=1" },
    { "matcher/max_row_difference_px=0" },
    { "matcher/initial_window_px=40" },
    { "refinement/patch_radius_px=15" },
    { "refinement/max_shift_px=0" },
    { "estimator/ransac_confidence=1" },
    { "estimator/min_inliers=12" },
    { "odometry/min_reference_stereo_matches=12" },
    { "odometry/disparity_offset_px=-5" },
    { "odometry/disparity_offset_max_information=100" },
    { "bucketing/max_per_bucket=0" },
  };
  for (const std::vector<std::string>& assignments : valid)
  {
    StereoOdometryParams params;
    applyParameterOverrides(assignments, params);
    EXPECT_EQ(params.validate(), "") << assignments.front();
  }
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
