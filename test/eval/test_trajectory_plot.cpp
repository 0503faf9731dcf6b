// The top-view plot: size, colours present, orientation of the axes.

#include "msd_vo/eval/trajectory_plot.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <stdexcept>
#include <vector>

namespace msd_vo
{
namespace
{
std::vector<Eigen::Isometry3d> line(const Eigen::Vector3d& step, std::size_t frames)
{
  std::vector<Eigen::Isometry3d> poses;
  for (std::size_t i = 0; i < frames; ++i)
  {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = static_cast<double>(i) * step;
    poses.push_back(pose);
  }
  return poses;
}

// Pixels close to a BGR colour.
cv::Mat colourMask(const cv::Mat& image, const cv::Scalar& colour)
{
  cv::Mat mask;
  cv::inRange(image, colour - cv::Scalar(20, 20, 20), colour + cv::Scalar(20, 20, 20), mask);
  return mask;
}

const cv::Scalar kEstimateColour(30, 60, 225);
const cv::Scalar kStartColour(40, 170, 40);

TEST(TrajectoryPlot, GroundTruthOnlyHasNoEstimateColour)
{
  TrajectoryPlotParams params;
  params.title = "straight ahead";
  const cv::Mat image = plotTrajectoryTopView(line({ 0.0, 0.0, 1.0 }, 100), {}, params);
  ASSERT_EQ(image.cols, 900);
  ASSERT_EQ(image.rows, 700);
  ASSERT_EQ(image.type(), CV_8UC3);
  EXPECT_EQ(cv::countNonZero(colourMask(image, kEstimateColour)), 0);

  // Driving along +z goes up the image: the start marker sits in the lower half.
  const cv::Moments start = cv::moments(colourMask(image, kStartColour), true);
  ASSERT_GT(start.m00, 20.0);
  // the legend also shows a start marker: look below the legend rows only
  const cv::Mat lower = colourMask(image, kStartColour)(cv::Rect(0, 350, 900, 350));
  EXPECT_GT(cv::countNonZero(lower), 20);
}

TEST(TrajectoryPlot, XGrowsToTheRightAndEstimateIsDrawn)
{
  const std::vector<Eigen::Isometry3d> ground_truth = line({ 1.0, 0.0, 0.0 }, 50);
  const std::vector<Eigen::Isometry3d> estimate = line({ 1.0, 0.0, 0.1 }, 50);
  const cv::Mat image = plotTrajectoryTopView(ground_truth, estimate);
  const cv::Mat estimate_pixels = colourMask(image, kEstimateColour);
  EXPECT_GT(cv::countNonZero(estimate_pixels), 500);
  // The estimate climbs as x grows (z up in the image): at the right end it lies above the
  // ground truth. The band excludes the legend, which goes to the empty top-left corner.
  const cv::Rect right_band(image.cols * 3 / 4, 0, image.cols / 4, image.rows);
  const cv::Moments estimate_end = cv::moments(estimate_pixels(right_band), true);
  const cv::Moments ground_truth_end = cv::moments(colourMask(image, cv::Scalar(40, 40, 40))(right_band), true);
  ASSERT_GT(estimate_end.m00, 0.0);
  ASSERT_GT(ground_truth_end.m00, 0.0);
  EXPECT_LT(estimate_end.m01 / estimate_end.m00 + 20.0, ground_truth_end.m01 / ground_truth_end.m00);
}

TEST(TrajectoryPlot, StandingStillAndBadInput)
{
  const std::vector<Eigen::Isometry3d> still(10, Eigen::Isometry3d::Identity());
  EXPECT_NO_THROW(plotTrajectoryTopView(still, still));
  EXPECT_THROW(plotTrajectoryTopView({}, {}), std::runtime_error);
  TrajectoryPlotParams tiny;
  tiny.width = 100;
  EXPECT_THROW(plotTrajectoryTopView(still, {}, tiny), std::runtime_error);
}

}  // namespace
}  // namespace msd_vo
