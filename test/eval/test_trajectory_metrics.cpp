// Trajectory metrics on synthetic trajectories whose errors are known in closed form.

#include "msd_vo/eval/evaluation_report.h"
#include "msd_vo/eval/kitti_metric.h"
#include "msd_vo/eval/trajectory_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{
constexpr double kDegToRad = M_PI / 180.0;

Eigen::Matrix3d yaw(double angle)
{
  // KITTI camera frame: y points down, so a turn of the car is a rotation about y.
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

// A winding drive with pitch and roll wobble: rotations that do not commute, 1.5 m per frame.
std::vector<Eigen::Isometry3d> windingTrajectory(std::size_t frames)
{
  std::vector<Eigen::Isometry3d> poses;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < frames; ++i)
  {
    poses.push_back(pose);
    const double t = static_cast<double>(i);
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = yaw(0.02 * std::sin(0.01 * t)) *
                    Eigen::AngleAxisd(0.003 * std::cos(0.05 * t), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                    Eigen::AngleAxisd(0.002 * std::sin(0.07 * t), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    step.translation() = Eigen::Vector3d(0.05 * std::sin(0.1 * t), 0.01, 1.5);
    pose = pose * step;
  }
  return poses;
}

// Straight along +z in exact 1 m steps (exact distances), with arbitrary orientations.
std::vector<Eigen::Isometry3d> straightTrajectory(std::size_t frames, bool rotate)
{
  std::mt19937 random(42);
  std::uniform_real_distribution<double> angle(-0.3, 0.3);
  std::vector<Eigen::Isometry3d> poses;
  for (std::size_t i = 0; i < frames; ++i)
  {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (rotate)
    {
      pose.linear() = (Eigen::AngleAxisd(angle(random), Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(angle(random), Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(angle(random), Eigen::Vector3d::UnitZ()))
                          .toRotationMatrix();
    }
    pose.translation() = Eigen::Vector3d(0.0, 0.0, static_cast<double>(i));
    poses.push_back(pose);
  }
  return poses;
}

std::vector<Eigen::Isometry3d> scaled(std::vector<Eigen::Isometry3d> poses, double scale)
{
  for (Eigen::Isometry3d& pose : poses)
  {
    pose.translation() *= scale;
  }
  return poses;
}

TEST(KittiMetric, IdenticalTrajectoriesGiveExactlyZero)
{
  const std::vector<Eigen::Isometry3d> poses = windingTrajectory(900);
  const KittiMetricResult kitti = computeKittiMetric(poses, poses);
  EXPECT_EQ(kitti.rule, SegmentRule::Absolute);
  EXPECT_GT(kitti.segment_count, 100u);
  EXPECT_EQ(kitti.translation_error_percent, 0.0);
  EXPECT_EQ(kitti.rotation_error_deg_per_m, 0.0);
  for (const SegmentLengthSummary& row : kitti.per_length)
  {
    EXPECT_GT(row.segment_count, 0u) << row.length;
    EXPECT_EQ(row.translation_error_percent, 0.0) << row.length;
    EXPECT_EQ(row.rotation_error_deg_per_m, 0.0) << row.length;
  }

  for (const DeltaUnit unit : { DeltaUnit::Frames, DeltaUnit::Meters })
  {
    RpeParams params;
    params.unit = unit;
    params.delta = unit == DeltaUnit::Frames ? 1.0 : 10.0;
    const RpeResult rpe = computeRpe(poses, poses, params);
    EXPECT_GT(rpe.pairs.size(), 100u);
    EXPECT_EQ(rpe.translation.max, 0.0);
    EXPECT_EQ(rpe.rotation.max, 0.0);
  }

  AteParams none;
  none.alignment = Alignment::None;
  EXPECT_EQ(computeAte(poses, poses, none).translation.max, 0.0);
  // Umeyama goes through an SVD, so an aligned copy is zero only up to rounding.
  EXPECT_LT(computeAte(poses, poses).translation.max, 1e-9);
  AteParams sim3;
  sim3.alignment = Alignment::Sim3;
  EXPECT_LT(computeAte(poses, poses, sim3).translation.max, 1e-9);
}

TEST(KittiMetric, OnePercentScaleErrorGivesOnePercent)
{
  const std::vector<Eigen::Isometry3d> ground_truth = straightTrajectory(1000, true);
  const std::vector<Eigen::Isometry3d> estimate = scaled(ground_truth, 1.01);
  const KittiMetricResult kitti = computeKittiMetric(ground_truth, estimate);
  EXPECT_EQ(kitti.rule, SegmentRule::Absolute);
  ASSERT_EQ(kitti.per_length.size(), 8u);
  EXPECT_NEAR(kitti.translation_error_percent, 1.0, 1e-6);
  EXPECT_NEAR(kitti.rotation_error_deg_per_m, 0.0, 1e-9);
  for (const SegmentLengthSummary& row : kitti.per_length)
  {
    EXPECT_NEAR(row.translation_error_percent, 1.0, 1e-6) << row.length;
  }
  // 1000 frames at 1 m: a segment of L m starting at frame f exists for f + L <= 999.
  EXPECT_EQ(kitti.per_length[0].segment_count, 90u);  // f = 0 ... 890
  EXPECT_EQ(kitti.per_length[7].segment_count, 20u);  // f = 0 ... 190

  AteParams sim3;
  sim3.alignment = Alignment::Sim3;
  const AteResult ate = computeAte(ground_truth, estimate, sim3);
  EXPECT_NEAR(ate.scale, 1.0 / 1.01, 1e-12);
  EXPECT_LT(ate.translation.rmse, 1e-9);
}

TEST(KittiMetric, LastFrameIsTheFirstReachingTheLength)
{
  const std::vector<Eigen::Isometry3d> poses = straightTrajectory(300, false);
  const KittiMetricResult kitti = computeKittiMetric(poses, poses);
  ASSERT_FALSE(kitti.segments.empty());
  for (const SegmentError& segment : kitti.segments)
  {
    // distance is exactly the frame index: the segment ends at first + length, not one frame later.
    EXPECT_EQ(segment.last_frame, segment.first_frame + static_cast<std::size_t>(segment.length));
    EXPECT_EQ(segment.first_frame % 10, 0u);
  }
}

TEST(KittiMetric, ConstantYawDriftPerMetreGivesThatRate)
{
  const double drift_deg_per_m = 0.02;
  const std::vector<Eigen::Isometry3d> ground_truth = straightTrajectory(900, false);
  std::vector<Eigen::Isometry3d> estimate = ground_truth;
  for (std::size_t i = 0; i < estimate.size(); ++i)
  {
    // distance from the start is i metres
    estimate[i].linear() = yaw(drift_deg_per_m * kDegToRad * static_cast<double>(i));
  }
  const KittiMetricResult kitti = computeKittiMetric(ground_truth, estimate);
  EXPECT_NEAR(kitti.rotation_error_deg_per_m, drift_deg_per_m, 1e-9);
  for (const SegmentLengthSummary& row : kitti.per_length)
  {
    EXPECT_NEAR(row.rotation_error_deg_per_m, drift_deg_per_m, 1e-9) << row.length;
  }
  // The per-frame RPE sees the per-frame increment of 0.02 deg.
  const RpeResult rpe = computeRpe(ground_truth, estimate);
  EXPECT_NEAR(rpe.rotation.rmse, drift_deg_per_m, 1e-9);
}

TEST(KittiMetric, ShortSequenceUsesFractionsOfThePath)
{
  const std::vector<Eigen::Isometry3d> ground_truth = straightTrajectory(64, false);  // 63 m
  const KittiMetricResult kitti = computeKittiMetric(ground_truth, scaled(ground_truth, 1.01));
  EXPECT_EQ(kitti.rule, SegmentRule::ShortSequence);
  EXPECT_DOUBLE_EQ(kitti.path_length, 63.0);
  ASSERT_EQ(kitti.per_length.size(), 4u);
  const double expected_lengths[] = { 12.6, 25.2, 37.8, 50.4 };
  // first frames 0, 10, ...: a segment exists when f + length <= 63
  const std::size_t expected_counts[] = { 6, 4, 3, 2 };
  for (std::size_t k = 0; k < 4; ++k)
  {
    EXPECT_NEAR(kitti.per_length[k].length, expected_lengths[k], 1e-12);
    EXPECT_EQ(kitti.per_length[k].segment_count, expected_counts[k]) << k;
  }
  EXPECT_NE(kitti.rule_description.find("short sequence"), std::string::npos) << kitti.rule_description;
  EXPECT_NE(kitti.rule_description.find("20, 40, 60, 80 %"), std::string::npos) << kitti.rule_description;
  // The chord is not a whole number of metres, so 1 % holds to rounding of the segment end only.
  EXPECT_NEAR(kitti.translation_error_percent, 1.0, 0.1);

  // At 100 m the devkit lengths apply again (one 100 m segment, from frame 0).
  const std::vector<Eigen::Isometry3d> hundred_metres = straightTrajectory(101, false);
  const KittiMetricResult long_enough = computeKittiMetric(hundred_metres, hundred_metres);
  EXPECT_EQ(long_enough.rule, SegmentRule::Absolute);
  EXPECT_EQ(long_enough.segment_count, 1u);
}

TEST(KittiMetric, NominalLengthFiguresDivideByTheNominalLength)
{
  // Short sequence, 1 % scale error: divided by the distance covered each segment reads 1 %; the
  // devkit's divisor, the nominal length, is shorter (the segment overshoots it to the next whole
  // metre here), so its figure is 1 % x covered / nominal, averaged over the segments.
  const std::vector<Eigen::Isometry3d> ground_truth = straightTrajectory(64, false);  // 63 m
  const KittiMetricResult kitti = computeKittiMetric(ground_truth, scaled(ground_truth, 1.01));
  ASSERT_EQ(kitti.rule, SegmentRule::ShortSequence);
  double expected = 0.0;
  for (const SegmentError& segment : kitti.segments)
    expected += 1.0 * segment.path_length / segment.length;
  expected /= static_cast<double>(kitti.segments.size());
  EXPECT_NEAR(kitti.translation_error_percent_nominal, expected, 1e-9);
  EXPECT_GT(kitti.translation_error_percent_nominal, kitti.translation_error_percent + 0.01);
  EXPECT_NEAR(kitti.rotation_error_deg_per_m_nominal, 0.0, 1e-9);

  // Under the devkit's own lengths both are the same figure.
  const std::vector<Eigen::Isometry3d> long_drive = straightTrajectory(1000, true);
  const KittiMetricResult absolute = computeKittiMetric(long_drive, scaled(long_drive, 1.01));
  ASSERT_EQ(absolute.rule, SegmentRule::Absolute);
  EXPECT_NEAR(absolute.translation_error_percent_nominal, absolute.translation_error_percent, 1e-12);
  EXPECT_NEAR(absolute.rotation_error_deg_per_m_nominal, absolute.rotation_error_deg_per_m, 1e-12);
}

TEST(KittiMetric, StandingStillHasNoSegments)
{
  const std::vector<Eigen::Isometry3d> still(20, Eigen::Isometry3d::Identity());
  const KittiMetricResult kitti = computeKittiMetric(still, still);
  EXPECT_EQ(kitti.segment_count, 0u);
  EXPECT_TRUE(std::isnan(kitti.translation_error_percent));
  EXPECT_TRUE(std::isnan(kitti.translation_error_percent_nominal));
}

TEST(KittiMetric, RejectsMismatchedOrTooShortTrajectories)
{
  const std::vector<Eigen::Isometry3d> poses = straightTrajectory(50, false);
  const std::vector<Eigen::Isometry3d> fewer(poses.begin(), poses.begin() + 49);
  try
  {
    computeKittiMetric(poses, fewer);
    FAIL() << "no exception for 50 vs 49 poses";
  }
  catch (const std::runtime_error& error)
  {
    const std::string message = error.what();
    EXPECT_NE(message.find("pose count mismatch"), std::string::npos) << message;
    EXPECT_NE(message.find("50"), std::string::npos) << message;
    EXPECT_NE(message.find("49"), std::string::npos) << message;
  }
  const std::vector<Eigen::Isometry3d> one(1, Eigen::Isometry3d::Identity());
  EXPECT_THROW(computeKittiMetric(one, one), std::runtime_error);
  EXPECT_THROW(computeAte(poses, fewer), std::runtime_error);
  EXPECT_THROW(computeRpe(one, one), std::runtime_error);
  EXPECT_THROW(evaluateTrajectory(poses, fewer), std::runtime_error);
  EXPECT_THROW(describeGroundTruth(one), std::runtime_error);
}

TEST(TrajectoryError, RpePairsFollowEvo)
{
  const std::vector<Eigen::Isometry3d> poses = straightTrajectory(11, false);
  using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;
  EXPECT_EQ(relativePosePairs(poses, 3.0, DeltaUnit::Frames), (Pairs{ { 0, 3 }, { 3, 6 }, { 6, 9 } }));
  // Path: the accumulation restarts at each recorded index and frame 0 is not recorded.
  EXPECT_EQ(relativePosePairs(poses, 2.5, DeltaUnit::Meters), (Pairs{ { 3, 6 }, { 6, 9 } }));
  EXPECT_EQ(relativePosePairs(poses, 2.0, DeltaUnit::Meters), (Pairs{ { 2, 4 }, { 4, 6 }, { 6, 8 }, { 8, 10 } }));
  EXPECT_TRUE(relativePosePairs(poses, 20.0, DeltaUnit::Meters).empty());
  EXPECT_THROW(relativePosePairs(poses, 1.5, DeltaUnit::Frames), std::runtime_error);
  EXPECT_THROW(relativePosePairs(poses, 0.0, DeltaUnit::Meters), std::runtime_error);
}

TEST(TrajectoryError, PairsComeFromTheEstimateUnlessAskedOtherwise)
{
  const std::vector<Eigen::Isometry3d> ground_truth = straightTrajectory(41, false);
  const std::vector<Eigen::Isometry3d> estimate = scaled(ground_truth, 2.0);
  RpeParams params;
  params.unit = DeltaUnit::Meters;
  params.delta = 10.0;
  EXPECT_EQ(computeRpe(ground_truth, estimate, params).pairs.size(), 7u);  // ids 5, 10, ..., 40
  params.pairs_from_reference = true;
  EXPECT_EQ(computeRpe(ground_truth, estimate, params).pairs.size(), 3u);  // ids 10, 20, 30, 40
}

TEST(TrajectoryError, AteAlignmentRemovesARigidMotion)
{
  const std::vector<Eigen::Isometry3d> ground_truth = windingTrajectory(200);
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
  offset.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 2.0, 3.0).normalized()).toRotationMatrix();
  offset.translation() = Eigen::Vector3d(5.0, -3.0, 12.0);
  std::vector<Eigen::Isometry3d> estimate;
  for (const Eigen::Isometry3d& pose : ground_truth)
  {
    estimate.push_back(offset * pose);
  }
  EXPECT_LT(computeAte(ground_truth, estimate).translation.rmse, 1e-9);
  AteParams none;
  none.alignment = Alignment::None;
  EXPECT_GT(computeAte(ground_truth, estimate, none).translation.rmse, 1.0);
  // A world-frame change leaves the relative errors untouched.
  EXPECT_LT(computeKittiMetric(ground_truth, estimate).translation_error_percent, 1e-9);
}

TEST(TrajectoryError, StatisticsMatchNumpyConventions)
{
  const ErrorStatistics even = computeStatistics({ 4.0, 1.0, 3.0, 2.0 });
  EXPECT_DOUBLE_EQ(even.median, 2.5);
  EXPECT_DOUBLE_EQ(even.mean, 2.5);
  EXPECT_DOUBLE_EQ(even.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(even.std_dev, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(even.min, 1.0);
  EXPECT_DOUBLE_EQ(even.max, 4.0);
  EXPECT_DOUBLE_EQ(computeStatistics({ 5.0, 1.0, 3.0 }).median, 3.0);
  const ErrorStatistics empty = computeStatistics({});
  EXPECT_EQ(empty.count, 0u);
  EXPECT_TRUE(std::isnan(empty.rmse));
}

TEST(TrajectoryError, AlignmentNamesRoundTrip)
{
  for (const Alignment alignment : { Alignment::None, Alignment::SE3, Alignment::Sim3 })
  {
    EXPECT_EQ(parseAlignment(alignmentName(alignment)), alignment);
  }
  EXPECT_THROW(parseAlignment("SE3x"), std::runtime_error);
}

// The ground truth of a camera frame turned by @p turn: each pose's orientation times turn^T, so
// that every motion's translation is turned by @p turn as the ground truth sees it.
std::vector<Eigen::Isometry3d> withTurnedCameraFrame(std::vector<Eigen::Isometry3d> poses, const Eigen::Matrix3d& turn)
{
  for (Eigen::Isometry3d& pose : poses)
    pose.linear() = pose.linear() * turn.transpose();
  return poses;
}

// The ground truth's motions chained with an extra yaw of drift_deg_per_m for each metre driven.
std::vector<Eigen::Isometry3d> withYawDrift(const std::vector<Eigen::Isometry3d>& ground_truth, double drift_deg_per_m)
{
  std::vector<Eigen::Isometry3d> estimate{ ground_truth.front() };
  for (std::size_t i = 1; i < ground_truth.size(); ++i)
  {
    Eigen::Isometry3d step = ground_truth[i - 1].inverse() * ground_truth[i];
    step.linear() = yaw(drift_deg_per_m * kDegToRad * step.translation().norm()) * step.linear();
    estimate.push_back(estimate.back() * step);
  }
  return estimate;
}

TEST(TravelDirection, IdenticalTrajectoriesHaveNoOffset)
{
  const std::vector<Eigen::Isometry3d> poses = windingTrajectory(40);
  const TravelDirectionOffset direction = computeTravelDirectionOffset(poses, poses);
  EXPECT_EQ(direction.pairs, relativePosePairs(poses, 1.0, DeltaUnit::Meters).size());
  EXPECT_EQ(direction.pairs, 38u);  // 1.5 m a frame: every frame from frame 1 on
  EXPECT_EQ(direction.lateral.mean, 0.0);
  EXPECT_EQ(direction.vertical.max, 0.0);
  EXPECT_EQ(direction.vertical.min, 0.0);
}

TEST(TravelDirection, ATurnedCameraFrameIsAConstantOffset)
{
  // Heading 0.4 deg further right: the azimuth differs by exactly that in every pair.
  const std::vector<Eigen::Isometry3d> estimate = windingTrajectory(60);
  const TravelDirectionOffset right = computeTravelDirectionOffset(withTurnedCameraFrame(estimate, yaw(0.4 * kDegToRad)), estimate);
  EXPECT_NEAR(right.lateral.mean, 0.4, 1e-9);
  EXPECT_NEAR(right.lateral.std_dev, 0.0, 1e-9);
  EXPECT_NEAR(right.vertical.mean, 0.0, 1e-6);

  // Heading 0.25 deg further down (+y): a turn about -x. The drive moves 0.05 m sideways a frame
  // at most, so the elevation differs by the angle up to that.
  const Eigen::Matrix3d down = Eigen::AngleAxisd(-0.25 * kDegToRad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const TravelDirectionOffset lower = computeTravelDirectionOffset(withTurnedCameraFrame(estimate, down), estimate);
  EXPECT_NEAR(lower.vertical.mean, 0.25, 1e-4);
  EXPECT_NEAR(lower.lateral.mean, 0.0, 1e-4);

  // The offset adds translational error in proportion to the length, about no rotational error.
  const KittiMetricResult metric = computeKittiMetric(withTurnedCameraFrame(estimate, yaw(0.4 * kDegToRad)), estimate);
  EXPECT_NEAR(metric.translation_error_percent, 100.0 * 0.4 * kDegToRad, 0.02);
}

TEST(TravelDirection, TakingTheOffsetOutLeavesTheDriftAlone)
{
  // The ground truth's frame turned 0.3 deg right and 0.2 deg down against a drifting estimate
  // (0.0005 deg/m of yaw): the offset costs about 0.6 % of t_err (0.36 deg), and taking it out
  // leaves the drift's error, which the turn barely changes.
  const std::vector<Eigen::Isometry3d> ground_truth = windingTrajectory(200);
  const std::vector<Eigen::Isometry3d> estimate = withYawDrift(ground_truth, 0.0005);
  const Eigen::Matrix3d turn =
      yaw(0.3 * kDegToRad) * Eigen::AngleAxisd(-0.2 * kDegToRad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const std::vector<Eigen::Isometry3d> calibrated = withTurnedCameraFrame(ground_truth, turn);
  const TravelDirectionOffset offset = computeTravelDirectionOffset(calibrated, estimate);
  EXPECT_NEAR(offset.lateral.mean, 0.3, 0.02);
  EXPECT_NEAR(offset.vertical.mean, 0.2, 0.02);

  const KittiMetricResult drift_only = computeKittiMetric(ground_truth, estimate);
  const KittiMetricResult with_offset = computeKittiMetric(calibrated, estimate);
  const KittiMetricResult taken_out = computeKittiMetric(calibrated, withoutTravelDirectionOffset(estimate, offset));
  EXPECT_GT(drift_only.translation_error_percent, 0.01);
  EXPECT_GT(with_offset.translation_error_percent, drift_only.translation_error_percent + 0.4);
  std::cout << "drift only " << drift_only.translation_error_percent << " %, with the offset "
            << with_offset.translation_error_percent << " %, taken out " << taken_out.translation_error_percent << " %\n";
  EXPECT_NEAR(taken_out.translation_error_percent, drift_only.translation_error_percent,
              0.05 * drift_only.translation_error_percent);
  EXPECT_NEAR(taken_out.rotation_error_deg_per_m, drift_only.rotation_error_deg_per_m,
              0.05 * drift_only.rotation_error_deg_per_m);

  // Without a measured offset there is nothing to take out.
  EXPECT_THROW(withoutTravelDirectionOffset(estimate, TravelDirectionOffset()), std::runtime_error);
}

TEST(TravelDirection, DrivingBackwardsWrapsTheAzimuth)
{
  // Backwards along -z: azimuths near +-180 deg; a 0.3 deg turn still reads 0.3, not -359.7.
  std::vector<Eigen::Isometry3d> estimate = straightTrajectory(20, false);
  for (Eigen::Isometry3d& pose : estimate)
    pose.translation() = -pose.translation();
  const TravelDirectionOffset direction =
      computeTravelDirectionOffset(withTurnedCameraFrame(estimate, yaw(0.3 * kDegToRad)), estimate);
  EXPECT_EQ(direction.pairs, 18u);
  EXPECT_NEAR(direction.lateral.mean, 0.3, 1e-9);
  EXPECT_NEAR(direction.lateral.max, 0.3, 1e-9);
}

TEST(TravelDirection, PairsWithoutAnEstimatedMotionOrAGroundTruthThatStandsStillGiveNoOffset)
{
  const std::vector<Eigen::Isometry3d> moving = straightTrajectory(10, true);
  const std::vector<Eigen::Isometry3d> still(10, Eigen::Isometry3d::Identity());
  const TravelDirectionOffset lost = computeTravelDirectionOffset(moving, still);
  EXPECT_EQ(lost.pairs, 0u);
  EXPECT_TRUE(std::isnan(lost.lateral.mean));
  EXPECT_EQ(computeTravelDirectionOffset(still, moving).pairs, 0u);
  EXPECT_THROW(computeTravelDirectionOffset(moving, moving, 0.0), std::runtime_error);
  EXPECT_THROW(computeTravelDirectionOffset(moving, still, -1.0), std::runtime_error);
  EXPECT_THROW(computeTravelDirectionOffset(moving, std::vector<Eigen::Isometry3d>(9)), std::runtime_error);
}

TEST(EvaluationReport, TextAndJsonNameTheFigures)
{
  const std::vector<Eigen::Isometry3d> ground_truth = straightTrajectory(64, false);
  const EvaluationReport report =
      evaluateTrajectory(ground_truth, scaled(ground_truth, 1.01), EvaluationParams(), "test \"run\"");
  const std::string text = formatReportText(report);
  for (const char* expected : { "frames               64", "63.00 m", "short sequence", "t_err", " %\n",
                                "ATE (alignment se3)", "RPE (delta 1 frame, 63 pairs)", "RPE (delta 10 m",
                                "Direction of travel, ground truth minus estimate (62 frame pairs 1 m apart",
                                "  lateral  0.000 +- 0.000 deg",
                                "KITTI metric of the estimate turned by this mean offset: t_err 1.000 %" })
  {
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  }
  const std::string json = formatReportJson(report);
  for (const char* expected : { "\"title\": \"test \\\"run\\\"\"", "\"frames\": 64", "\"rule\": \"short_sequence\"",
                                "\"alignment\": \"se3\"", "\"rpe_per_frame\": {", "\"translation_error_percent\": 1",
                                "\"travel_direction\": {", "\"pair_distance_m\": 1", "\"kitti_without_offset\": {" })
  {
    EXPECT_NE(json.find(expected), std::string::npos) << expected << "\n" << json;
  }
  int depth = 0;
  for (const char c : json)
  {
    depth += (c == '{' || c == '[') ? 1 : (c == '}' || c == ']') ? -1 : 0;
    ASSERT_GE(depth, 0);
  }
  EXPECT_EQ(depth, 0);

  // Standing still: no segment, no 10 m pair; the JSON says null instead of nan.
  const std::vector<Eigen::Isometry3d> still(5, Eigen::Isometry3d::Identity());
  const std::string still_json = formatReportJson(evaluateTrajectory(still, still));
  EXPECT_NE(still_json.find("\"translation_error_percent\": null"), std::string::npos) << still_json;
  EXPECT_EQ(still_json.find("nan"), std::string::npos) << still_json;
  const std::string still_text = formatReportText(evaluateTrajectory(still, still));
  EXPECT_NE(still_text.find("n/a: the ground truth moves too little for a pair"), std::string::npos) << still_text;
  EXPECT_EQ(still_text.find("turned by this mean offset"), std::string::npos) << still_text;
  EXPECT_EQ(still_json.find("kitti_without_offset"), std::string::npos) << still_json;

  const std::string gt_only = formatReportText(describeGroundTruth(ground_truth, "gt"));
  EXPECT_NE(gt_only.find("63.00 m (ground truth)"), std::string::npos) << gt_only;
}

}  // namespace
}  // namespace msd_vo
