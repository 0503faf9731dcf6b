// refineMatch on a smooth random texture shifted by known sub-pixel amounts, at the borders and
// on flat patches.

#include "msd_vo/core/subpixel_refinement.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <vector>

namespace msd_vo
{
namespace
{

/// A smooth random texture (white noise blurred with sigma @p blur_px, stretched to 20..235),
/// as float so that shifted copies can be rendered before rounding.
cv::Mat smoothTexture(int width, int height, std::uint64_t seed, double blur_px = 1.5)
{
  cv::Mat noise(height, width, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::Mat smooth;
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), blur_px);
  cv::normalize(smooth, smooth, 20.0, 235.0, cv::NORM_MINMAX);
  return smooth;
}

/// @p image moved by (dx, dy) px: the content at p appears at p + (dx, dy); bilinear, 8-bit.
cv::Mat shifted(const cv::Mat& image, double dx, double dy)
{
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1.0, 0.0, dx, 0.0, 1.0, dy);
  cv::Mat out;
  cv::warpAffine(image, out, m, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  cv::Mat out8;
  out.convertTo(out8, CV_8U);
  return out8;
}

cv::Mat to8(const cv::Mat& image)
{
  cv::Mat out;
  image.convertTo(out, CV_8U);
  return out;
}

double median(std::vector<double> values)
{
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

struct Shift
{
  double dx;
  double dy;
};

class RefineShift : public ::testing::TestWithParam<Shift>
{
};

/// A corner of the 160 x 120 test texture (at least 10 px from the border), where it truly is in
/// the target moved by a shift, and the integer position nearest to that (the match to refine).
struct ShiftedCorner
{
  cv::Point anchor;
  cv::Point2d truth;
  cv::Point start;
};

std::vector<ShiftedCorner> shiftedCorners(const cv::Mat& anchor, const Shift& shift)
{
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(anchor, corners, 200, 0.01, 6.0);
  std::vector<ShiftedCorner> out;
  for (const cv::Point2f& corner : corners)
  {
    const cv::Point anchor_point(cvRound(corner.x), cvRound(corner.y));
    if (anchor_point.x < 10 || anchor_point.y < 10 || anchor_point.x >= 150 || anchor_point.y >= 110)
      continue;
    const cv::Point2d truth(anchor_point.x + shift.dx, anchor_point.y + shift.dy);
    out.push_back({ anchor_point, truth,
                    cv::Point(static_cast<int>(std::lround(truth.x)), static_cast<int>(std::lround(truth.y))) });
  }
  return out;
}

/// Refines about 150 corners of the smooth test texture moved by @p shift with patches of radius
/// @p radius, prints the figures and checks the median error per axis, the 80th percentile of the
/// error and that the refinement cuts the integer positions' RMS error to 0.6 of it.
void expectShiftRecovered(const Shift& shift, int radius, double median_bound, double p80_bound)
{
  const cv::Mat texture = smoothTexture(160, 120, 7);
  const cv::Mat anchor = to8(texture);
  // A brightness offset between the images: the zero-mean cost must not care.
  const cv::Mat target = shifted(texture, shift.dx, shift.dy) + cv::Scalar(12);
  RefinementParams params;
  params.patch_radius_px = radius;
  std::vector<double> error_x;
  std::vector<double> error_y;
  std::vector<double> error;
  double refined_sq = 0.0;
  double integer_sq = 0.0;
  for (const ShiftedCorner& c : shiftedCorners(anchor, shift))
  {
    const cv::Point& anchor_point = c.anchor;
    const cv::Point2d& truth = c.truth;
    const cv::Point& start = c.start;
    cv::Point2f refined;
    ASSERT_TRUE(refineMatch(anchor, anchor_point, target, start, params, refined)) << "at " << anchor_point;
    error_x.push_back(refined.x - truth.x);
    error_y.push_back(refined.y - truth.y);
    error.push_back(std::hypot(error_x.back(), error_y.back()));
    refined_sq += error.back() * error.back();
    integer_sq += std::pow(start.x - truth.x, 2) + std::pow(start.y - truth.y, 2);
  }
  ASSERT_GT(error.size(), 100u);
  const double n = static_cast<double>(error.size());
  std::sort(error.begin(), error.end());
  const double refined_rms = std::sqrt(refined_sq / n);
  const double integer_rms = std::sqrt(integer_sq / n);
  std::cout << "shift (" << shift.dx << ", " << shift.dy << ") px, patch radius " << radius << ", " << error.size()
            << " corners: median error " << median(error_x) << ", " << median(error_y) << " px, 80 % within "
            << error[error.size() * 8 / 10] << " px, largest " << error.back() << " px, RMS " << refined_rms
            << " px (integer positions " << integer_rms << " px)\n";
  EXPECT_LT(std::abs(median(error_x)), median_bound);
  EXPECT_LT(std::abs(median(error_y)), median_bound);
  EXPECT_LT(error[error.size() * 8 / 10], p80_bound) << "80th percentile of the error";
  if (integer_rms > 0.0)
  {
    EXPECT_LT(refined_rms, 0.6 * integer_rms) << "refinement must cut the error of integer positions";
  }
  else
  {
    EXPECT_LT(refined_rms, 0.12);
  }
}

// The pipeline refines at corners, so the test does too: about 150 corners of the texture (at
// least 10 px from the border), each matched at the integer position nearest to the truth.
//
// The 7x7 patch, measured when the test was written (the line printed), over the five shifts:
// median error per axis <= 0.084 px, 80 % of the corners within 0.09..0.32 px, RMS 0.07..0.25 px,
// i.e. 0.34..0.43 of the integer positions' RMS; single corners off by up to 0.16..0.76 px. The
// 3-point parabola is not more precise than that: the costs at -1 and +1 px sum over different
// pixels, and it locks towards integer positions near half-pixel shifts. The bounds leave some
// margin; without the parabola step (integer positions) every shift but (0, 0) fails them.
TEST_P(RefineShift, RecoversTheShift)
{
  expectShiftRecovered(GetParam(), 3, 0.1, 0.4);
}

// The default 5x5 patch on the same smooth texture (blurred white noise, little structure within
// 5 px) is less precise: median error per axis <= 0.126 px, 80 % within 0.15..0.44 px, RMS
// 0.45..0.56 of the integer positions'; single corners off by up to 1.7 px (shift 0.5, 0). On the
// rendered street and the KITTI frames it is not (README, The 5x5 refinement patch).
TEST_P(RefineShift, RecoversTheShiftWithTheDefaultPatch)
{
  ASSERT_EQ(RefinementParams().patch_radius_px, 2);
  expectShiftRecovered(GetParam(), RefinementParams().patch_radius_px, 0.15, 0.5);
}

INSTANTIATE_TEST_SUITE_P(SubPixelShifts, RefineShift,
                         ::testing::Values(Shift{ 0.3, -0.2 }, Shift{ -0.4, 0.45 }, Shift{ 0.0, 0.0 },
                                           Shift{ 0.1, 0.25 }, Shift{ 0.5, 0.0 }));

// An exposure step: the target is 30 % brighter (gain) besides the offset. The zero-mean SSD
// then weighs the brighter image's contrast into its cost and its minimum moves; the normalised
// cross-correlation does not care. Same corners and bounds as RecoversTheShift.
TEST(RefineMatch, CrossCorrelationFindsTheShiftThroughAGainChange)
{
  const cv::Mat texture = smoothTexture(160, 120, 7);
  const cv::Mat anchor = to8(texture);
  const Shift shift{ 0.3, -0.2 };
  const cv::Mat target = shifted(texture * 1.3 - 40.0, shift.dx, shift.dy);
  const RefinementParams params;
  std::vector<double> error[2];  // ZeroMeanSsd, Ncc
  for (const ShiftedCorner& c : shiftedCorners(anchor, shift))
  {
    int k = 0;
    for (PatchCost cost : { PatchCost::ZeroMeanSsd, PatchCost::Ncc })
    {
      cv::Point2f refined;
      if (refineMatch(anchor, c.anchor, target, c.start, params, refined, cost))
        error[k].push_back(std::hypot(refined.x - c.truth.x, refined.y - c.truth.y));
      ++k;
    }
  }
  ASSERT_GT(error[1].size(), 100u);
  for (std::vector<double>& e : error)
    std::sort(e.begin(), e.end());
  const double ssd_80 = error[0][error[0].size() * 8 / 10];
  const double ncc_80 = error[1][error[1].size() * 8 / 10];
  std::cout << "gain 1.3: 80 % of the corners within " << ssd_80 << " px (zero-mean SSD, " << error[0].size()
            << " refined) and " << ncc_80 << " px (cross-correlation, " << error[1].size() << " refined); median "
            << median(error[0]) << " and " << median(error[1]) << " px\n";
  EXPECT_LT(ncc_80, 0.4);
  EXPECT_LT(median(error[1]), 0.15);
  EXPECT_LT(ncc_80, ssd_80);
}

TEST(RefineMatch, CrossCorrelationRefinesAnExactMatchToItself)
{
  // As for the zero-mean SSD (PatchAtTheBorder...), the fit's own bias is taken off: the same
  // patch, here 1.5 times as bright, refines to its start.
  const cv::Mat texture = smoothTexture(100, 80, 9);
  const cv::Mat anchor = to8(texture);
  const cv::Mat brighter = to8(texture * 1.5 - 60.0);
  for (const cv::Point& point : { cv::Point(30, 30), cv::Point(50, 40), cv::Point(70, 50) })
  {
    cv::Point2f refined;
    ASSERT_TRUE(refineMatch(anchor, point, anchor, point, RefinementParams(), refined, PatchCost::Ncc)) << point;
    EXPECT_FLOAT_EQ(refined.x, static_cast<float>(point.x)) << point;
    EXPECT_FLOAT_EQ(refined.y, static_cast<float>(point.y)) << point;
    ASSERT_TRUE(refineMatch(anchor, point, brighter, point, RefinementParams(), refined, PatchCost::Ncc)) << point;
    EXPECT_NEAR(refined.x, point.x, 0.02) << point;
    EXPECT_NEAR(refined.y, point.y, 0.02) << point;
  }
  // A flat target has no correlation anywhere: nothing to refine.
  const cv::Mat flat(80, 100, CV_8U, cv::Scalar(128));
  cv::Point2f refined;
  EXPECT_FALSE(refineMatch(anchor, cv::Point(50, 40), flat, cv::Point(50, 40), RefinementParams(), refined,
                           PatchCost::Ncc));
  EXPECT_EQ(refined, cv::Point2f(50.0f, 40.0f));
}

TEST(PatchBrightness, IsTheMeanGreyLevelAndFollowsTheGain)
{
  const cv::Mat flat(40, 40, CV_8U, cv::Scalar(77));
  EXPECT_EQ(patchBrightness(flat, cv::Point(20, 20), 3), 77.0);
  // Stripes of 100 and 140: 5 of the 9 columns of a 9 x 9 patch centred on a bright one are bright.
  cv::Mat stripes(40, 40, CV_8U, cv::Scalar(100));
  for (int x = 0; x < 40; x += 2)
    stripes.col(x).setTo(140);
  EXPECT_DOUBLE_EQ(patchBrightness(stripes, cv::Point(20, 20), 4), (5.0 * 140.0 + 4.0 * 100.0) / 9.0);
  const cv::Mat texture = smoothTexture(100, 80, 3);
  const double plain = patchBrightness(to8(texture * 0.8), cv::Point(50, 40), 3);
  const double brighter = patchBrightness(to8(texture * 1.2), cv::Point(50, 40), 3);
  EXPECT_NEAR(brighter / plain, 1.5, 0.01);
  // The patch must lie inside the image.
  EXPECT_EQ(patchBrightness(flat, cv::Point(2, 20), 3), -1.0);
  EXPECT_EQ(patchBrightness(flat, cv::Point(20, 37), 3), -1.0);
  EXPECT_EQ(patchBrightness(flat, cv::Point(3, 36), 3), 77.0);
}

TEST(RefineMatch, SlidesToTheMinimumFromAnOffCorner)
{
  // The matched corner is 2 px (x) and 1 px (y) away from the true position 1.3, -0.2 px off:
  // the integer search must walk there (max_shift_px = 2) and then refine.
  const cv::Mat texture = smoothTexture(160, 120, 8);
  const cv::Mat anchor = to8(texture);
  const cv::Mat target = shifted(texture, 1.3, -0.2);
  const cv::Point anchor_point(80, 60);
  RefinementParams params;
  params.patch_radius_px = 3;  // the smooth texture is located to 0.25 px with the 7x7 patch (see RecoversTheShift)
  cv::Point2f refined;
  ASSERT_TRUE(refineMatch(anchor, anchor_point, target, cv::Point(79, 61), params, refined));
  EXPECT_NEAR(refined.x, 81.3, 0.25);
  EXPECT_NEAR(refined.y, 59.8, 0.25);

  // Not allowed to move that far: no minimum near the corner.
  RefinementParams short_leash = params;
  short_leash.max_shift_px = 1;
  EXPECT_FALSE(refineMatch(anchor, anchor_point, target, cv::Point(78, 61), short_leash, refined));
  EXPECT_EQ(refined, cv::Point2f(78.0f, 61.0f));
}

TEST(RefineMatch, SlidesFromTheStartInEveryDirection)
{
  // The true position 1.2 px from the matched corner towards each of its eight neighbours: the
  // first step of the integer search must be able to go to any of them. Until 2026-12-24 it could
  // not go left or up (those costs were compared before the centre's was known), and the fit was
  // clamped half a pixel from the start: 1.2 px from the truth for the left and up directions.
  const cv::Mat texture = smoothTexture(160, 120, 8);
  const cv::Mat anchor = to8(texture);
  const cv::Point anchor_point(80, 60);
  RefinementParams params;
  params.patch_radius_px = 3;  // the smooth texture is located to 0.25 px with the 7x7 patch (see RecoversTheShift)
  for (int dy = -1; dy <= 1; ++dy)
  {
    for (int dx = -1; dx <= 1; ++dx)
    {
      if (dx == 0 && dy == 0)
        continue;
      const cv::Point2d shift(1.2 * dx, 1.2 * dy);
      const cv::Mat target = shifted(texture, shift.x, shift.y);
      cv::Point2f refined;
      ASSERT_TRUE(refineMatch(anchor, anchor_point, target, anchor_point, params, refined)) << "towards " << shift;
      EXPECT_NEAR(refined.x, anchor_point.x + shift.x, 0.25) << "towards " << shift;
      EXPECT_NEAR(refined.y, anchor_point.y + shift.y, 0.25) << "towards " << shift;
    }
  }
}

TEST(RefineMatch, FlatPatchReturnsFalseAndTheStart)
{
  const cv::Mat flat(100, 100, CV_8U, cv::Scalar(128));
  const cv::Mat other_flat(100, 100, CV_8U, cv::Scalar(90));
  cv::Point2f refined(-1.0f, -1.0f);
  EXPECT_FALSE(refineMatch(flat, cv::Point(50, 50), other_flat, cv::Point(48, 52), RefinementParams(), refined));
  EXPECT_EQ(refined, cv::Point2f(48.0f, 52.0f));
}

TEST(RefineMatch, PatchAtTheBorderReturnsFalseAndTheStart)
{
  const cv::Mat texture = to8(smoothTexture(100, 80, 9));
  const RefinementParams params = [] {
    RefinementParams p;
    p.patch_radius_px = 3;  // with max_shift_px 2 the target needs a margin of 6 px
    return p;
  }();
  cv::Point2f refined;
  // Target too close to each border.
  for (const cv::Point& start : { cv::Point(5, 40), cv::Point(94, 40), cv::Point(50, 5), cv::Point(50, 74) })
  {
    EXPECT_FALSE(refineMatch(texture, cv::Point(50, 40), texture, start, params, refined)) << start;
    EXPECT_EQ(refined, cv::Point2f(start)) << start;
  }
  // Anchor too close to the border (margin 3 px).
  EXPECT_FALSE(refineMatch(texture, cv::Point(2, 40), texture, cv::Point(50, 40), params, refined));
  EXPECT_EQ(refined, cv::Point2f(50.0f, 40.0f));
  // The smallest margins that work (same image: the answer is the start, up to the parabola's
  // imprecision).
  EXPECT_TRUE(refineMatch(texture, cv::Point(3, 3), texture, cv::Point(3, 3), [] {
    RefinementParams p;
    p.max_shift_px = 0;
    p.patch_radius_px = 2;
    return p;
  }(), refined));
  EXPECT_TRUE(refineMatch(texture, cv::Point(50, 40), texture, cv::Point(50, 40), params, refined));
  EXPECT_NEAR(refined.x, 50.0f, 0.1);
  EXPECT_NEAR(refined.y, 40.0f, 0.1);
  EXPECT_TRUE(refineMatch(texture, cv::Point(93, 73), texture, cv::Point(93, 73), params, refined));
  EXPECT_FALSE(refineMatch(texture, cv::Point(94, 73), texture, cv::Point(94, 73), params, refined));
}

TEST(ScaledPatch, FollowsTheScaleAboutTheCentrePixel)
{
  // A ramp of 10 grey levels per column: bilinear interpolation reproduces it exactly, so the
  // scaled patch's columns read the ramp at centre + offset / scale.
  cv::Mat ramp(7, 7, CV_8U);
  for (int y = 0; y < 7; ++y)
    for (int x = 0; x < 7; ++x)
      ramp.at<uchar>(y, x) = static_cast<uchar>(100 + 10 * x);
  const cv::Mat same = scaledPatch(ramp, 1.0);
  EXPECT_EQ(same.data, ramp.data) << "scale 1 is the patch itself";
  const cv::Mat twice = scaledPatch(ramp, 2.0);
  ASSERT_EQ(twice.size(), ramp.size());
  for (int x = 0; x < 7; ++x)
    EXPECT_EQ(twice.at<uchar>(3, x), 100 + 10 * (3.0 + (x - 3) / 2.0)) << "column " << x;
  // Shrunk to half, the outer columns need pixels beyond the patch: the border's are repeated.
  const cv::Mat half = scaledPatch(ramp, 0.5);
  EXPECT_EQ(half.at<uchar>(3, 3), 130);
  EXPECT_EQ(half.at<uchar>(3, 4), 150);
  EXPECT_EQ(half.at<uchar>(3, 6), 160);
  EXPECT_EQ(half.at<uchar>(3, 0), 100);
  // No scale to apply: the patch unchanged.
  for (double bad : { 0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity() })
    EXPECT_EQ(scaledPatch(ramp, bad).data, ramp.data) << bad;
}

// A track's patch from where it was born, compared with a later image in which the camera has
// come closer: the texture (finer than the other tests', blurred by 0.7 px: detail within the 5x5
// patch) looks 1.25 times larger, scaled about the image centre, then moved by a sub-pixel shift.
// Refined against the patch as it was born, the minimum moves with the texture's asymmetry;
// against scaledPatch() it finds the point. Measured when the test was written (the line
// printed): median error 0.077 px against 0.177 px as born, 80 % within 0.146 against 0.264 px; at
// scale 1 both read 0.102 px. On the smoother texture of the other tests (1.5 px) the gain is
// small (0.197 against 0.221 px): the 5x5 patch holds little structure there.
TEST(ScaledPatch, RefinesAPointSeenLargerBetterThanThePatchAsBorn)
{
  const double scale = 1.25;
  const Shift shift{ 0.3, -0.2 };
  const cv::Mat texture = smoothTexture(160, 120, 7, 0.7);
  const cv::Mat anchor = to8(texture);
  const cv::Point2d centre(80.0, 60.0);
  const cv::Matx23d seen_larger(scale, 0.0, centre.x * (1.0 - scale) + shift.dx, 0.0, scale,
                                centre.y * (1.0 - scale) + shift.dy);
  cv::Mat target;
  cv::warpAffine(texture, target, seen_larger, texture.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  target = to8(target);
  const RefinementParams params;
  const int radius = params.patch_radius_px + 1;  // as the window keeps it: one pixel more
  std::vector<double> error[2];                   // as born, scaled
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(anchor, corners, 200, 0.01, 6.0);
  for (const cv::Point2f& corner : corners)
  {
    const cv::Point p(cvRound(corner.x), cvRound(corner.y));
    const cv::Point2d truth(centre.x + scale * (p.x - centre.x) + shift.dx,
                            centre.y + scale * (p.y - centre.y) + shift.dy);
    const cv::Point start(static_cast<int>(std::lround(truth.x)), static_cast<int>(std::lround(truth.y)));
    if (p.x < 20 || p.y < 20 || p.x >= 140 || p.y >= 100)
      continue;  // truth and its patch inside the target
    const cv::Mat born = anchor(cv::Rect(p.x - radius, p.y - radius, 2 * radius + 1, 2 * radius + 1));
    const cv::Point middle(radius, radius);
    cv::Point2f as_born;
    cv::Point2f scaled;
    if (!refineMatch(born, middle, target, start, params, as_born) ||
        !refineMatch(scaledPatch(born, scale), middle, target, start, params, scaled))
      continue;
    error[0].push_back(std::hypot(as_born.x - truth.x, as_born.y - truth.y));
    error[1].push_back(std::hypot(scaled.x - truth.x, scaled.y - truth.y));
  }
  ASSERT_GT(error[0].size(), 60u);
  const double median_born = median(error[0]);
  const double median_scaled = median(error[1]);
  for (std::vector<double>& e : error)
    std::sort(e.begin(), e.end());
  const double p80_born = error[0][error[0].size() * 8 / 10];
  const double p80_scaled = error[1][error[1].size() * 8 / 10];
  std::cout << "seen 1.25 times larger, " << error[0].size() << " corners: median error " << median_scaled
            << " px scaled, " << median_born << " px as born; 80 % within " << p80_scaled << " and " << p80_born
            << " px\n";
  EXPECT_LT(median_scaled, 0.6 * median_born);
  EXPECT_LT(p80_scaled, 0.75 * p80_born);
  EXPECT_LT(median_scaled, 0.1);
}

TEST(RefinementParams, CostSwitchesToCrossCorrelationAtTheThreshold)
{
  RefinementParams p;  // gain_change_threshold 0.1
  EXPECT_EQ(p.costFor(1.0), PatchCost::ZeroMeanSsd);
  EXPECT_EQ(p.costFor(1.05), PatchCost::ZeroMeanSsd);
  EXPECT_EQ(p.costFor(0.95), PatchCost::ZeroMeanSsd);
  EXPECT_EQ(p.costFor(1.3), PatchCost::Ncc);
  EXPECT_EQ(p.costFor(0.7), PatchCost::Ncc);
  p.gain_change_threshold = 0.0;
  EXPECT_EQ(p.costFor(1.0), PatchCost::Ncc);
}

TEST(RefinementParams, ValidateNamesTheBadField)
{
  EXPECT_EQ(RefinementParams().validate(), "");
  RefinementParams p;
  p.patch_radius_px = 0;
  EXPECT_NE(p.validate().find("refinement/patch_radius_px"), std::string::npos);
  p = RefinementParams();
  p.max_shift_px = -1;
  EXPECT_NE(p.validate().find("refinement/max_shift_px"), std::string::npos);
  p = RefinementParams();
  p.gain_change_threshold = -0.1;
  EXPECT_NE(p.validate().find("refinement/gain_change_threshold"), std::string::npos);
  p.gain_change_threshold = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(p.validate().find("refinement/gain_change_threshold"), std::string::npos);
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
