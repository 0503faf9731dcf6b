// The core's sub-pixel refinement on the rendered street, against the exact right-image position
// of each left FAST corner's scene point: unbiased where the patch shows one surface, biased
// towards the nearer surface where it spans a depth edge. The second is a property of any patch
// comparison, not of the refiner (an exhaustive search shows it more strongly). Measured with the
// refiner's descent as mended on 2026-12-24 (README, The refiner's descent).

#include "msd_vo/core/subpixel_refinement.h"
#include "msd_vo/dataset/synthetic_sequence.h"
#include "msd_vo/dataset/synthetic_world.h"
#include "scene_geometry.h"

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>

#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

namespace msd_vo
{
namespace
{

/// Signed errors [px] of right-image x positions: found minus exact; those over 1 px (a wrong
/// minimum, which the estimator's RANSAC rejects) are only counted.
struct SignedErrors
{
  std::vector<double> values;
  int gross = 0;

  void add(double error)
  {
    if (std::abs(error) > 1.0)
      ++gross;
    else
      values.push_back(error);
  }

  double mean() const
  {
    double sum = 0.0;
    for (double v : values)
      sum += v;
    return sum / values.size();
  }
  double rms() const
  {
    double sum = 0.0;
    for (double v : values)
      sum += v * v;
    return std::sqrt(sum / values.size());
  }
  double standardError() const
  {
    const double m = mean();
    double sum = 0.0;
    for (double v : values)
      sum += (v - m) * (v - m);
    return std::sqrt(sum / (values.size() - 1) / values.size());
  }
};

/// Zero-mean SSD of the left patch (radius @p radius) at (u, v) against the right image at
/// sub-pixel x, row v (bilinear).
double zeroMeanSsdAt(const cv::Mat& left, int u, int v, const cv::Mat& right, double x, int radius)
{
  double sum_l = 0.0;
  double sum_r = 0.0;
  double sum_sq = 0.0;
  for (int dy = -radius; dy <= radius; ++dy)
  {
    for (int dx = -radius; dx <= radius; ++dx)
    {
      const double xr = x + dx;
      const int x0 = static_cast<int>(std::floor(xr));
      const double a = xr - x0;
      const double r = (1.0 - a) * right.at<uchar>(v + dy, x0) + a * right.at<uchar>(v + dy, x0 + 1);
      const double l = left.at<uchar>(v + dy, u + dx);
      sum_l += l;
      sum_r += r;
      sum_sq += (l - r) * (l - r);
    }
  }
  const double n = (2 * radius + 1) * (2 * radius + 1);
  const double mean_difference = (sum_l - sum_r) / n;
  return sum_sq - n * mean_difference * mean_difference;
}

/// The right-image x where the left patch fits best, searched in 0.02 px steps within 1 px of @p x.
double exhaustiveMatch(const cv::Mat& left, int u, int v, const cv::Mat& right, double x, int radius)
{
  double best_cost = std::numeric_limits<double>::infinity();
  double best_x = x;
  for (int k = -50; k <= 50; ++k)
  {
    const double candidate = x + 0.02 * k;
    const double c = zeroMeanSsdAt(left, u, v, right, candidate, radius);
    if (c < best_cost)
    {
      best_cost = c;
      best_x = candidate;
    }
  }
  return best_x;
}

struct RefinementErrors
{
  SignedErrors one_surface;      // every pixel of the patch on the corner's surface
  SignedErrors two_surfaces;     // the patch spans a depth edge or a crease
  SignedErrors two_exhaustive;   // the same patches, exhaustive search instead of the refiner
};

/// Left FAST corners (threshold 30, as the detector's default) of five frames of the default street
/// (seed 1, camera effects on) whose scene point the right camera sees, refined in the right image
/// from the integer position nearest the exact one with patches of radius @p radius.
RefinementErrors measureRefinementErrors(int radius)
{
  SyntheticSequenceOptions options;
  options.frames = 200;
  options.render.threads = 2;
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  const SyntheticWorld world = makeSyntheticWorld(options, trajectory);
  const StereoCamera& camera = options.camera;
  RefinementParams params;
  params.patch_radius_px = radius;
  SubpixelRefiner refiner(params);
  RefinementErrors errors;
  for (int frame : { 20, 60, 100, 140, 180 })
  {
    cv::Mat left;
    cv::Mat right;
    renderSyntheticFrame(world, options, trajectory, frame, left, right);
    const Eigen::Isometry3d T_world_left = trajectory.T_world_left[frame];
    const Eigen::Isometry3d T_world_right = T_world_left * Eigen::Translation3d(camera.baseline, 0.0, 0.0);
    std::vector<cv::KeyPoint> corners;
    cv::FAST(left, corners, 30, true);
    for (const cv::KeyPoint& corner : corners)
    {
      const int u = cvRound(corner.pt.x);
      const int v = cvRound(corner.pt.y);
      if (u < 10 || v < 10 || u > left.cols - 11 || v > left.rows - 11)
        continue;
      const auto hit = test::castThroughPixel(world, camera, T_world_left, u, v);
      if (!hit)
        continue;
      if (!test::seenFrom(world, T_world_right.translation(), hit->point))
        continue;  // occluded in the right image
      const double exact_x = camera.projectLeft(T_world_right.inverse() * hit->point).x();
      if (exact_x < 12 || exact_x > right.cols - 13)
        continue;
      cv::Point2f refined;
      if (!refiner.setAnchor(left, cv::Point(u, v)) || !refiner.refine(right, cv::Point(cvRound(exact_x), v), refined))
        continue;
      bool one_surface = true;
      for (int dy = -radius; dy <= radius && one_surface; ++dy)
      {
        for (int dx = -radius; dx <= radius && one_surface; ++dx)
        {
          const auto neighbour = test::castThroughPixel(world, camera, T_world_left, u + dx, v + dy);
          one_surface = neighbour && test::sameSurface(*neighbour, *hit);
        }
      }
      const double error = refined.x - exact_x;
      if (one_surface)
      {
        errors.one_surface.add(error);
      }
      else
      {
        errors.two_surfaces.add(error);
        errors.two_exhaustive.add(exhaustiveMatch(left, u, v, right, exact_x, radius) - exact_x);
      }
    }
  }
  auto print = [](const char* name, const SignedErrors& e) {
    std::cout << "  " << name << ": " << e.values.size() << " within 1 px (" << e.gross << " beyond), mean " << e.mean()
              << " px (standard error " << e.standardError() << "), RMS " << e.rms() << " px\n";
  };
  std::cout << "patch radius " << radius << ":\n";
  print("one surface", errors.one_surface);
  print("two surfaces", errors.two_surfaces);
  print("two surfaces, exhaustive search", errors.two_exhaustive);
  return errors;
}

/// With the default patch (5x5), measured once.
const RefinementErrors& defaultPatchErrors()
{
  static const RefinementErrors errors = measureRefinementErrors(RefinementParams().patch_radius_px);
  return errors;
}

/// With the 7x7 patch, the default before 2026-12-24, measured once.
const RefinementErrors& formerPatchErrors()
{
  static const RefinementErrors errors = measureRefinementErrors(3);
  return errors;
}

// Default patch (5x5), measured at seed 1: 2025 corners within 1 px (10 more beyond), mean
// +0.001 px (standard error 0.002), RMS 0.100 px. A bias subtracted with the wrong sign or a
// parabola vertex fitted the wrong way round fails the mean or the RMS. The descent that could not
// go left or up (before 2026-12-24) read +0.003 px here, from the integer positions nearest the
// truth, and +0.02 px from the matched corners: RefineMatch.SlidesFromTheStartInEveryDirection
// catches it.
TEST(RefinementOnStreet, MatchesOfOneSurfaceAreUnbiased)
{
  ASSERT_EQ(RefinementParams().patch_radius_px, 2) << "the figures below are for the default patch";
  const SignedErrors& errors = defaultPatchErrors().one_surface;
  ASSERT_GE(errors.values.size(), 1500u);
  EXPECT_LT(errors.gross, static_cast<int>(errors.values.size() / 100));
  EXPECT_LT(std::abs(errors.mean()), 0.01);
  EXPECT_LT(errors.rms(), 0.15);
}

// Foreground fattening: a patch around a corner next to a nearer surface fits where the nearer
// surface moves, so the right-image x comes out too small (the disparity too large). Measured with
// the 7x7 patch: 737 corners within 1 px (59 more beyond), refiner -0.029 px (standard error
// 0.009), RMS 0.26 px (one surface: 0.107 px); the exhaustive search -0.082 px. The 5x5 patch:
// 687 corners (51 beyond), -0.025 px (standard error 0.010), RMS 0.26 px; exhaustive -0.075 px.
TEST(RefinementOnStreet, PatchesAcrossADepthEdgeSeeTheNearerSurface)
{
  for (const RefinementErrors* errors : { &formerPatchErrors(), &defaultPatchErrors() })
  {
    ASSERT_GE(errors->two_surfaces.values.size(), 500u);
    EXPECT_LT(errors->two_surfaces.mean(), -2.0 * errors->two_surfaces.standardError());
    EXPECT_LT(errors->two_exhaustive.mean(), -0.04);
    EXPECT_GT(errors->two_surfaces.rms(), 2.0 * errors->one_surface.rms());
  }
}

// The default 5x5 patch spans fewer depth edges (687 against 737 of the corners within 1 px) and is
// no noisier on one surface (RMS 0.100 against 0.107 px); at a depth edge it is about as biased
// (-0.025 against -0.029 px). Before the descent was mended it read -0.0095 against -0.027 px:
// that difference was the descent's, not the patch's.
TEST(RefinementOnStreet, TheDefaultPatchSpansFewerDepthEdges)
{
  const RefinementErrors& small = defaultPatchErrors();
  const RefinementErrors& former = formerPatchErrors();
  EXPECT_LT(small.two_surfaces.values.size(), former.two_surfaces.values.size());
  EXPECT_LT(small.one_surface.rms(), 1.1 * former.one_surface.rms());
}

}  // namespace
}  // namespace msd_vo
