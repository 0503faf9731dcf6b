// The pluggable descriptor stage: the factory and its parameters, every descriptor's contract
// (dimension, type, normalisation, row i <-> keypoint i, border rows, determinism, translation,
// brightness offset), known values of G-SURF and SURF on tiny images (computed here by hand or by a
// plain per-pixel reference), the binary matching path, and the whole pipeline with each
// descriptor on a short synthetic drive.

#include "msd_vo/core/descriptor_extractor.h"
#include "msd_vo/core/gsurf_descriptor.h"
#include "msd_vo/core/opencv_descriptors.h"
#include "msd_vo/core/stereo_odometry.h"
#include "msd_vo/core/surf_descriptor.h"

#include "msd_vo/dataset/synthetic_sequence.h"

#include "synthetic_drive.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <algorithm>
#include <vector>

namespace msd_vo
{
namespace
{

const DescriptorType kAllTypes[] = { DescriptorType::Msd, DescriptorType::GSurf, DescriptorType::Surf,
                                     DescriptorType::Sift, DescriptorType::Orb };
/// What this build can make: all five, or all but SIFT where OpenCV has none (see SiftAvailability).
const std::vector<DescriptorType> kTypes = availableDescriptorTypes();

bool available(DescriptorType type)
{
  return std::find(kTypes.begin(), kTypes.end(), type) != kTypes.end();
}

std::unique_ptr<DescriptorExtractor> make(DescriptorType type)
{
  DescriptorParams params;
  params.type = toString(type);
  return makeDescriptorExtractor(params);
}

/// Smooth random texture in [lo, hi] grey levels (blurred noise: corners and gradients everywhere).
cv::Mat texture(int width, int height, unsigned seed, int lo = 20, int hi = 200)
{
  cv::Mat noise(height, width, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, lo, hi, cv::NORM_MINMAX);
  cv::Mat image;
  noise.convertTo(image, CV_8U);
  return image;
}

std::vector<cv::KeyPoint> grid(int x0, int y0, int x1, int y1, int step)
{
  std::vector<cv::KeyPoint> keypoints;
  for (int y = y0; y <= y1; y += step)
    for (int x = x0; x <= x1; x += step)
      keypoints.emplace_back(cv::Point2f(static_cast<float>(x), static_cast<float>(y)), 7.0f, -1.0f);
  return keypoints;
}

cv::Mat describe(DescriptorExtractor& extractor, const cv::Mat& image, const std::vector<cv::KeyPoint>& keypoints)
{
  EXPECT_TRUE(extractor.setImage(image));
  cv::Mat descriptors;
  extractor.describe(keypoints, descriptors);
  return descriptors;
}

bool isZeroRow(const cv::Mat& descriptors, int row)
{
  return cv::countNonZero(descriptors.row(row)) == 0;
}

// ---------------------------------------------------------------------------------------------
// Names, parameters, factory

TEST(DescriptorParams, NamesRoundTripAndBadNamesAreListed)
{
  for (const DescriptorType type : kAllTypes)
    EXPECT_EQ(descriptorTypeFromString(toString(type)), type);
  EXPECT_EQ(toString(DescriptorType::GSurf), "gsurf");
  try
  {
    descriptorTypeFromString("brisk");
    ADD_FAILURE() << "no exception";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_EQ(std::string(e.what()), "descriptor/type = brisk: must be one of msd, gsurf, surf, sift, orb");
  }
}

TEST(DescriptorParams, DefaultsAreValidAndBadValuesAreNamed)
{
  EXPECT_EQ(DescriptorParams().validate(), "");
  EXPECT_EQ(DescriptorParams().type, "msd");
  DescriptorParams p;
  p.type = "MSD";  // case matters: the names are the parameter values
  EXPECT_NE(p.validate().find("descriptor/type = MSD"), std::string::npos) << p.validate();
  p = DescriptorParams();
  p.patch_size = 24;
  EXPECT_NE(p.validate().find("descriptor/patch_size = 24"), std::string::npos) << p.validate();
  p.patch_size = 3;
  EXPECT_NE(p.validate().find("descriptor/patch_size"), std::string::npos) << p.validate();
  p = DescriptorParams();
  p.patch_sizes = { 9, 15, 14 };
  EXPECT_NE(p.validate().find("descriptor/patch_sizes"), std::string::npos) << p.validate();
  EXPECT_THROW(makeDescriptorExtractor(p), std::invalid_argument);
}

TEST(DescriptorExtractor, FactoryMakesEachTypeWithItsContract)
{
  struct Expected
  {
    DescriptorType type;
    const char* name;
    int dimension;
    int element;
    int norm;
  };
  const Expected expected[] = { { DescriptorType::Msd, "MSD-108", 108, CV_32F, cv::NORM_L2 },
                                { DescriptorType::GSurf, "G-SURF", 64, CV_32F, cv::NORM_L2 },
                                { DescriptorType::Surf, "SURF", 64, CV_32F, cv::NORM_L2 },
                                { DescriptorType::Sift, "SIFT", 128, CV_32F, cv::NORM_L2 },
                                { DescriptorType::Orb, "ORB", 32, CV_8U, cv::NORM_HAMMING } };
  for (const Expected& e : expected)
  {
    if (!available(e.type))
      continue;
    const auto extractor = make(e.type);
    EXPECT_EQ(extractor->name(), e.name);
    EXPECT_EQ(extractor->dimension(), e.dimension) << e.name;
    EXPECT_EQ(extractor->descriptorType(), e.element) << e.name;
    EXPECT_EQ(extractor->normType(), e.norm) << e.name;
    // Every descriptor uses MSD's border for the 25 px patch, so the detector finds the same corners.
    EXPECT_EQ(extractor->borderPx(), 13) << e.name;
  }
  DescriptorParams two_scales;
  two_scales.patch_sizes = { 15, 25 };
  EXPECT_EQ(makeDescriptorExtractor(two_scales)->name(), "MSD-72");
}

TEST(MsdParams, PatchSizesForScalesAndFactor)
{
  EXPECT_EQ(MsdParams::patchSizesFor(3, 5.0 / 3.0), (std::vector<int>{ 9, 15, 25 }));
  EXPECT_EQ(MsdParams::patchSizesFor(4, 2.0), (std::vector<int>{ 3, 7, 13, 25 }));
  EXPECT_EQ(MsdParams::patchSizesFor(2, 1.5), (std::vector<int>{ 17, 25 }));  // 16.7 -> 17
  EXPECT_EQ(MsdParams::patchSizesFor(1, 1.5, 31), (std::vector<int>{ 31 }));
  // Factor 1.05: 23.8 and 22.7 both round to 23; the smaller is moved down to stay distinct.
  EXPECT_EQ(MsdParams::patchSizesFor(3, 1.05), (std::vector<int>{ 21, 23, 25 }));
  for (double f = 1.2; f <= 2.0001; f += 0.1)
  {
    for (int scales = 2; scales <= 4; ++scales)
    {
      MsdParams p;
      p.patch_sizes = MsdParams::patchSizesFor(scales, f);
      EXPECT_EQ(p.validate(), "") << scales << " scales, factor " << f;
      EXPECT_EQ(p.patch_sizes.back(), 25);
    }
  }
  EXPECT_THROW(MsdParams::patchSizesFor(5, 2.0), std::invalid_argument);  // 25 / 16 < 3
  EXPECT_THROW(MsdParams::patchSizesFor(0, 2.0), std::invalid_argument);
  EXPECT_THROW(MsdParams::patchSizesFor(3, 1.0), std::invalid_argument);
  EXPECT_THROW(MsdParams::patchSizesFor(3, 2.0, 24), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// The contract every descriptor keeps

TEST(DescriptorExtractor, RowsBelongToKeypointsAndBorderRowsAreZero)
{
  const cv::Mat image = texture(120, 90, 1);
  for (const DescriptorType type : kTypes)
  {
    const auto extractor = make(type);
    const int b = extractor->borderPx();
    // Inside keypoints, then ones just outside the border on every side, in a mixed order.
    std::vector<cv::KeyPoint> keypoints = grid(b, b, image.cols - 1 - b, image.rows - 1 - b, 16);
    const int inside = static_cast<int>(keypoints.size());
    const cv::Point2f outside[] = { { float(b - 1), 40.0f }, { 40.0f, float(b - 1) },
                                    { float(image.cols - b), 40.0f }, { 40.0f, float(image.rows - b) },
                                    { 0.0f, 0.0f } };
    for (const cv::Point2f& p : outside)
      keypoints.insert(keypoints.begin() + 2, cv::KeyPoint(p, 7.0f));
    const cv::Mat d = describe(*extractor, image, keypoints);
    ASSERT_EQ(d.rows, static_cast<int>(keypoints.size())) << extractor->name();
    ASSERT_EQ(d.cols, extractor->dimension());
    ASSERT_EQ(d.type(), extractor->descriptorType());
    for (int i = 0; i < d.rows; ++i)
    {
      const bool border = i >= 2 && i < 2 + 5;
      EXPECT_EQ(isZeroRow(d, i), border) << extractor->name() << " row " << i << " at " << keypoints[i].pt;
    }
    EXPECT_EQ(d.rows, inside + 5);

    // Row i depends on keypoint i only: the reversed list gives the reversed rows.
    std::vector<cv::KeyPoint> reversed(keypoints.rbegin(), keypoints.rend());
    const cv::Mat r = describe(*extractor, image, reversed);
    for (int i = 0; i < d.rows; ++i)
      EXPECT_EQ(cv::norm(d.row(i), r.row(d.rows - 1 - i), cv::NORM_INF), 0.0) << extractor->name() << " row " << i;

    // No image, or a wrong one: zero rows, setImage says false.
    const auto fresh = make(type);
    cv::Mat none;
    fresh->describe(keypoints, none);
    EXPECT_EQ(none.rows, d.rows);
    EXPECT_EQ(cv::countNonZero(none.reshape(1)), 0) << extractor->name();
    EXPECT_FALSE(fresh->setImage(cv::Mat()));
    EXPECT_FALSE(fresh->setImage(cv::Mat(50, 50, CV_8UC3, cv::Scalar::all(9))));
    EXPECT_FALSE(extractor->setImage(cv::Mat(50, 50, CV_32F, cv::Scalar::all(9))));
    extractor->describe(keypoints, none);
    EXPECT_EQ(cv::countNonZero(none.reshape(1)), 0) << extractor->name() << " after a rejected image";
  }
}

TEST(DescriptorExtractor, FloatDescriptorsAreUnitLength)
{
  const cv::Mat image = texture(120, 90, 2);
  for (const DescriptorType type : kTypes)
  {
    const auto extractor = make(type);
    if (extractor->descriptorType() != CV_32F)
      continue;
    const int b = extractor->borderPx();
    const cv::Mat d = describe(*extractor, image, grid(b, b, image.cols - 1 - b, image.rows - 1 - b, 9));
    for (int i = 0; i < d.rows; ++i)
      EXPECT_NEAR(cv::norm(d.row(i)), 1.0, 1e-5) << extractor->name() << " row " << i;
  }
  // A flat patch has no gradient: the zero vector, not NaN.
  const cv::Mat flat(60, 60, CV_8U, cv::Scalar(77));
  for (const DescriptorType type : { DescriptorType::Msd, DescriptorType::GSurf, DescriptorType::Surf,
                                     DescriptorType::Sift })
  {
    if (!available(type))
      continue;
    const auto extractor = make(type);
    const cv::Mat d = describe(*extractor, flat, grid(30, 30, 30, 30, 1));
    EXPECT_EQ(cv::countNonZero(d), 0) << extractor->name();
  }
}

TEST(DescriptorExtractor, DeterministicAndTranslationEquivariant)
{
  // The same content moved by (dx, dy) = (17, 6) px gives the same descriptors at the moved
  // keypoints (away from the image border, where SIFT's and ORB's smoothing sees the edge).
  const cv::Mat image = texture(160, 120, 3);
  cv::Mat moved(image.rows + 6, image.cols + 17, CV_8U, cv::Scalar(0));
  image.copyTo(moved(cv::Rect(17, 6, image.cols, image.rows)));
  const std::vector<cv::KeyPoint> keypoints = grid(45, 45, image.cols - 46, image.rows - 46, 5);
  std::vector<cv::KeyPoint> shifted = keypoints;
  for (cv::KeyPoint& k : shifted)
    k.pt += cv::Point2f(17.0f, 6.0f);
  for (const DescriptorType type : kTypes)
  {
    const auto a = make(type);
    const auto b = make(type);
    const cv::Mat first = describe(*a, image, keypoints);
    const cv::Mat again = describe(*a, image, keypoints);
    const cv::Mat other = describe(*b, image, keypoints);
    EXPECT_EQ(cv::norm(first, again, cv::NORM_INF), 0.0) << a->name();
    EXPECT_EQ(cv::norm(first, other, cv::NORM_INF), 0.0) << a->name();
    const cv::Mat at_moved = describe(*b, moved, shifted);
    EXPECT_LE(cv::norm(first, at_moved, cv::NORM_INF), 1e-6) << a->name();
    // And different keypoints get different descriptors (no constant output).
    EXPECT_GT(cv::norm(first.row(0), first.row(1), a->normType()), 0.0) << a->name();
  }
}

TEST(DescriptorExtractor, GradientDescriptorsIgnoreABrightnessOffset)
{
  const cv::Mat image = texture(120, 90, 4, 20, 200);
  const cv::Mat brighter = image + cv::Scalar(40);  // <= 240: no saturation
  const std::vector<cv::KeyPoint> keypoints = grid(20, 20, 99, 69, 7);
  for (const DescriptorType type : kTypes)
  {
    const auto extractor = make(type);
    const cv::Mat a = describe(*extractor, image, keypoints);
    const cv::Mat b = describe(*extractor, brighter, keypoints);
    // MSD, G-SURF and SURF: integer gradient / Haar sums, exactly unchanged. ORB compares smoothed
    // intensities: unchanged. SIFT: float gradients of the smoothed image, but OpenCV rounds each
    // entry to an integer 0..255 of a vector of norm about 512, so a rounding flip moves a
    // normalised entry by about 0.002: tolerance 0.005.
    const double tolerance = type == DescriptorType::Sift ? 0.005 : 0.0;
    EXPECT_LE(cv::norm(a, b, cv::NORM_INF), tolerance) << extractor->name();
  }
}

// ---------------------------------------------------------------------------------------------
// Known values

TEST(GSurfDescriptor, RampGivesTheHandComputedVector)
{
  // I(x, y) = 3x + 5y: dx = I(x+1) - I(x-1) = 6 and dy = 10 at every interior pixel. The 25 px
  // patch splits at round(k * 25 / 4) = 0, 6, 13, 19, 25: widths 6, 7, 6, 6. Sub-region (r, c)
  // with n = w_r * w_c pixels holds (6n, 10n, 6n, 10n); the squared norm is
  // (36 + 100 + 36 + 100) * sum n^2 = 272 * (36 + 49 + 36 + 36)^2 = 272 * 157^2.
  cv::Mat ramp(30, 30, CV_8U);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x)
      ramp.at<uchar>(y, x) = static_cast<uchar>(3 * x + 5 * y);
  GSurfDescriptor gsurf(25);
  const cv::Mat d = describe(gsurf, ramp, grid(15, 14, 15, 14, 1));
  ASSERT_EQ(d.cols, 64);
  const int widths[4] = { 6, 7, 6, 6 };
  const double norm = 157.0 * std::sqrt(272.0);
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      const double n = widths[r] * widths[c];
      const double expected[4] = { 6 * n / norm, 10 * n / norm, 6 * n / norm, 10 * n / norm };
      for (int k = 0; k < 4; ++k)
        EXPECT_NEAR(d.at<float>(0, (r * 4 + c) * 4 + k), expected[k], 1e-6) << "sub-region " << r << "," << c;
    }
  }
  // The top-left sub-region: n = 36, 6 * 36 / (157 sqrt(272)) = 0.0834199
  EXPECT_NEAR(d.at<float>(0, 0), 0.0834199, 1e-6);
}

TEST(SurfDescriptor, LayoutOfThe25PxWindow)
{
  SurfDescriptor surf(25);
  EXPECT_DOUBLE_EQ(surf.scale(), 1.25);
  EXPECT_EQ(surf.haarSize(), 2);
  // Wavelet centres at corners -11.5 .. 11.5 px (offsets -11 .. 12): the 2 px wavelets cover
  // columns -12 .. 12, exactly the 25 px patch, symmetric about the keypoint.
  const std::vector<int> expected = { -11, -10, -9, -8, -6, -5, -4, -3, -1, 0,
                                      1, 2, 4, 5, 6, 7, 9, 10, 11, 12 };
  EXPECT_EQ(surf.sampleOffsets(), expected);
  EXPECT_EQ(surf.borderPx(), 13);
}

TEST(SurfDescriptor, RampGivesTheHandComputedVector)
{
  // I(x, y) = 2x + 3y: a 2 px Haar wavelet gives dx = 2 rows * 2 = 4 and dy = 2 columns * 3 = 6 at
  // every sample. The Gaussian weight of sample (k, l) is g_k g_l with
  // g_k = exp(-((k - 9.5) s)^2 / (2 (3.3 s)^2)) = exp(-(k - 9.5)^2 / 21.78), whatever s; sub-region
  // (r, c) sums W = (sum of g_l, l in 5r..5r+4) (sum of g_k, k in 5c..5c+4) and holds
  // W (4, 6, 4, 6); the vector is divided by sqrt(4^2 + 6^2 + 4^2 + 6^2) sqrt(sum W^2).
  cv::Mat ramp(40, 40, CV_8U);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x)
      ramp.at<uchar>(y, x) = static_cast<uchar>(2 * x + 3 * y);
  SurfDescriptor surf(25);
  const cv::Mat d = describe(surf, ramp, grid(20, 19, 20, 19, 1));
  double g[4] = { 0, 0, 0, 0 };  // per block of 5 samples
  for (int k = 0; k < 20; ++k)
    g[k / 5] += std::exp(-(k - 9.5) * (k - 9.5) / 21.78);
  double sum_w2 = 0.0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      sum_w2 += g[r] * g[r] * g[c] * g[c];
  const double norm = std::sqrt(104.0 * sum_w2);
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      const double w = g[r] * g[c];
      const double expected[4] = { 4 * w / norm, 6 * w / norm, 4 * w / norm, 6 * w / norm };
      for (int k = 0; k < 4; ++k)
        EXPECT_NEAR(d.at<float>(0, (r * 4 + c) * 4 + k), expected[k], 1e-6) << "sub-region " << r << "," << c;
    }
  }
  // Inner sub-regions weigh more than corner ones (the Gaussian): 2.47 times for sigma 3.3 s.
  EXPECT_GT(d.at<float>(0, (1 * 4 + 1) * 4), 2.0f * d.at<float>(0, 0));
}

/// SURF straight from its description, with per-pixel sums instead of an integral image.
std::vector<double> referenceSurf(const cv::Mat& image, int cx, int cy)
{
  const double s = 25.0 / 20.0;
  const int h = 2;
  std::vector<double> out(64, 0.0);
  auto pixel = [&](int x, int y) { return static_cast<double>(image.at<uchar>(y, x)); };
  for (int l = 0; l < 20; ++l)
  {
    for (int k = 0; k < 20; ++k)
    {
      const double ax = (k - 9.5) * s;
      const double ay = (l - 9.5) * s;
      // Wavelet centred on the pixel corner nearest to the sample: corner x = X - 1/2 for the
      // integer X = floor(a + 1/2 + 1/2) (no ties for s = 1.25).
      const int X = cx + static_cast<int>(std::floor(ax + 1.0));
      const int Y = cy + static_cast<int>(std::floor(ay + 1.0));
      double dx = 0.0;
      double dy = 0.0;
      for (int y = Y - h / 2; y < Y + h / 2; ++y)
        for (int x = X - h / 2; x < X + h / 2; ++x)
        {
          dx += (x >= X ? 1.0 : -1.0) * pixel(x, y);
          dy += (y >= Y ? 1.0 : -1.0) * pixel(x, y);
        }
      const double sigma = 3.3 * s;
      const double w = std::exp(-(ax * ax + ay * ay) / (2 * sigma * sigma));
      const int base = ((l / 5) * 4 + k / 5) * 4;
      out[base + 0] += w * dx;
      out[base + 1] += w * dy;
      out[base + 2] += std::abs(w * dx);
      out[base + 3] += std::abs(w * dy);
    }
  }
  double n = 0.0;
  for (double v : out)
    n += v * v;
  for (double& v : out)
    v /= std::sqrt(n);
  return out;
}

TEST(SurfDescriptor, MatchesAPerPixelReference)
{
  const cv::Mat image = texture(80, 60, 5);
  SurfDescriptor surf(25);
  const std::vector<cv::KeyPoint> keypoints = grid(13, 13, 80 - 14, 60 - 14, 6);
  const cv::Mat d = describe(surf, image, keypoints);
  for (int i = 0; i < d.rows; ++i)
  {
    const std::vector<double> expected =
        referenceSurf(image, static_cast<int>(keypoints[i].pt.x), static_cast<int>(keypoints[i].pt.y));
    for (int j = 0; j < 64; ++j)
      ASSERT_NEAR(d.at<float>(i, j), expected[j], 2e-6) << "keypoint " << keypoints[i].pt << " entry " << j;
  }
}

// SIFT must not vanish from a platform whose OpenCV has it: the expectation comes from the OpenCV
// headers this test is compiled against, independently of the CMake logic that builds the core.
TEST(SiftDescriptor, AvailableExactlyWhereOpenCvHasIt)
{
#if defined(MSD_VO_TEST_SIFT_DISABLED_ON_PURPOSE)
  const bool expected = false;
  const char* why = "built with MSD_VO_WITHOUT_SIFT=ON";
#elif CV_VERSION_MAJOR > 4 || (CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR >= 4)
  const bool expected = true;
  const char* why = "OpenCV " CV_VERSION " has cv::SIFT in features2d";
#elif __has_include(<opencv2/xfeatures2d.hpp>)
  // OpenCV < 4.4 with opencv_contrib: SIFT works only where xfeatures2d was built with its
  // non-free algorithms; the core asks OpenCV, so here only its answer's form is checked.
  const bool expected = siftUnavailableReason().empty();
  const char* why = "OpenCV " CV_VERSION " has opencv_contrib's xfeatures2d";
  if (!expected)
  {
    EXPECT_NE(siftUnavailableReason().find("non-free"), std::string::npos) << siftUnavailableReason();
  }
#else
  const bool expected = false;
  const char* why = "OpenCV " CV_VERSION " has no SIFT";
#endif
  EXPECT_EQ(siftUnavailableReason().empty(), expected) << why << "; core says: '" << siftUnavailableReason() << "'";
  EXPECT_EQ(available(DescriptorType::Sift), expected) << why;
  DescriptorParams params;
  params.type = "sift";
  if (expected)
  {
    EXPECT_EQ(params.validate(), "") << why;
    EXPECT_EQ(make(DescriptorType::Sift)->name(), "SIFT");
  }
  else
  {
    EXPECT_EQ(params.validate().rfind("descriptor/type = sift: this msd_vo was built ", 0), 0u) << params.validate();
    EXPECT_THROW(makeDescriptorExtractor(params), std::invalid_argument);
    EXPECT_THROW(SiftDescriptor(25), std::invalid_argument);
  }
}

TEST(SiftDescriptor, KeypointSizeMakesThe4x4GridThePatch)
{
  if (!available(DescriptorType::Sift))
    GTEST_SKIP() << siftUnavailableReason();
  // OpenCV's grid is 4 cells of 3 * size / 2 px: 6 * size = 25 px.
  SiftDescriptor sift(25);
  EXPECT_FLOAT_EQ(6.0f * sift.keypointSize(), 25.0f);
  // Content far outside the window (> 16 px + smoothing) leaves the descriptor unchanged; content
  // inside the grid changes it.
  const cv::Mat image = texture(100, 100, 6);
  const std::vector<cv::KeyPoint> centre = grid(50, 50, 50, 50, 1);
  const cv::Mat d = describe(sift, image, centre);
  cv::Mat far = image.clone();
  far(cv::Rect(0, 0, 100, 20)).setTo(0);
  far(cv::Rect(0, 80, 100, 20)).setTo(255);
  EXPECT_LE(cv::norm(d, describe(sift, far, centre), cv::NORM_INF), 1e-6);
  cv::Mat near = image.clone();
  near(cv::Rect(58, 40, 4, 20)).setTo(255);  // 8..11 px right of the keypoint: inside the grid
  EXPECT_GT(cv::norm(d, describe(sift, near, centre), cv::NORM_INF), 0.01);
}

// ---------------------------------------------------------------------------------------------
// Matching binary descriptors

TEST(CircleMatcher, MatchesBinaryDescriptorsByHamming)
{
  // Left and right images of a textured plane 8 px apart: every ORB feature of the right image
  // finds its partner 8 px to the right in the left image.
  const cv::Mat left = texture(200, 100, 7);
  cv::Mat right(left.size(), CV_8U, cv::Scalar(0));
  left(cv::Rect(8, 0, 192, 100)).copyTo(right(cv::Rect(0, 0, 192, 100)));
  OrbDescriptor orb(25);
  ImageFeatures fl;
  ImageFeatures fr;
  fr.keypoints = grid(20, 20, 160, 80, 10);
  for (const cv::KeyPoint& k : fr.keypoints)
    fl.keypoints.emplace_back(k.pt + cv::Point2f(8.0f, 0.0f), 7.0f);
  orb.setImage(left);
  orb.describe(fl.keypoints, fl.descriptors);
  orb.setImage(right);
  orb.describe(fr.keypoints, fr.descriptors);
  ASSERT_EQ(fl.descriptors.type(), CV_8U);
  CircleMatcher matcher{ MatcherParams() };
  matcher.indexCurrentLeft(fl);
  std::vector<StereoPair> pairs;
  matcher.matchStereo(fr, pairs);
  EXPECT_GE(pairs.size(), fr.size() * 9 / 10);
  for (const StereoPair& p : pairs)
    EXPECT_EQ(p.left, p.right) << "right " << p.right << " matched left " << p.left;
}

// ---------------------------------------------------------------------------------------------
// The pipeline with every descriptor

/// 20 frames (about 15 m) of the synthetic drive.
struct ShortDrive : SyntheticDrive
{
  ShortDrive() : SyntheticDrive(20)
  {
  }
};

const ShortDrive& shortDrive()
{
  static const ShortDrive d;
  return d;
}

class PipelineWithDescriptor : public ::testing::TestWithParam<DescriptorType>
{
};

TEST_P(PipelineWithDescriptor, TracksAShortSyntheticDrive)
{
  const ShortDrive& d = shortDrive();
  StereoOdometryParams params;
  params.descriptor.type = toString(GetParam());
  StereoOdometry odometry(d.options.camera, params);
  double max_step_error = 0.0;
  FrameResult last;
  for (int i = 0; i < d.options.frames; ++i)
  {
    last = odometry.process(d.left[i], d.right[i], d.trajectory.times[i]);
    EXPECT_EQ(last.status, i == 0 ? TrackingStatus::FirstFrame : TrackingStatus::Ok)
        << toString(GetParam()) << " frame " << i << ": " << last.reason;
    if (i > 0)
    {
      EXPECT_GE(last.counts.inliers, 12) << toString(GetParam()) << " frame " << i;
      const Eigen::Isometry3d true_motion = d.ground_truth[i - 1].inverse() * d.ground_truth[i];
      max_step_error = std::max(max_step_error, (last.motion.translation() - true_motion.translation()).norm());
    }
  }
  const double path = d.trajectory.path_length;
  const double end_error = (last.pose.translation() - d.ground_truth.back().translation()).norm();
  std::cout << toString(GetParam()) << ": " << path << " m, end point " << end_error << " m off ("
            << 100.0 * end_error / path << " %), largest frame-to-frame error " << max_step_error << " m\n";
  // Tolerance: the end point within 3 % of the path, every frame-to-frame move within 0.15 m
  // (measured when this test was written: end point 0.35 % (MSD) to 1.1 % (SIFT) of the 16.5 m path,
  // frame-to-frame errors below 0.035 m for every descriptor).
  EXPECT_LT(end_error / path, 0.03) << toString(GetParam());
  EXPECT_LT(max_step_error, 0.15) << toString(GetParam());
}

INSTANTIATE_TEST_SUITE_P(AllDescriptors, PipelineWithDescriptor, ::testing::ValuesIn(kTypes),
                         [](const ::testing::TestParamInfo<DescriptorType>& info) { return toString(info.param); });

}  // namespace
}  // namespace msd_vo

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
