#include "msd_vo/core/msd_descriptor.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{

using Channel = MsdDescriptor::Channel;
const Channel kAllChannels[] = { Channel::Dx, Channel::Dy, Channel::AbsDx, Channel::AbsDy };

cv::Mat randomImage(int rows, int cols, unsigned seed, int max_value = 255)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(0, max_value);
  cv::Mat image(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y)
  {
    for (int x = 0; x < cols; ++x)
    {
      image.at<uchar>(y, x) = static_cast<uchar>(grey(rng));
    }
  }
  return image;
}

/// The gradient as the header defines it, straight from the pixels.
int bruteGradient(const cv::Mat& image, Channel channel, int x, int y)
{
  if (x == 0 || y == 0 || x == image.cols - 1 || y == image.rows - 1)
  {
    return 0;
  }
  const int dx = image.at<uchar>(y, x + 1) - image.at<uchar>(y, x - 1);
  const int dy = image.at<uchar>(y + 1, x) - image.at<uchar>(y - 1, x);
  switch (channel)
  {
    case Channel::Dx:
      return dx;
    case Channel::Dy:
      return dy;
    case Channel::AbsDx:
      return std::abs(dx);
    case Channel::AbsDy:
      return std::abs(dy);
  }
  return 0;
}

int64_t bruteBoxSum(const cv::Mat& image, Channel channel, int x0, int y0, int x1, int y1)
{
  int64_t sum = 0;
  for (int y = y0; y < y1; ++y)
  {
    for (int x = x0; x < x1; ++x)
    {
      sum += bruteGradient(image, channel, x, y);
    }
  }
  return sum;
}

/// The descriptor as the header defines it: direct sums over each sub-region's pixels, then L2.
std::vector<double> bruteDescriptor(const cv::Mat& image, int cx, int cy, const MsdParams& params)
{
  const int n = params.sub_regions;
  std::vector<double> d;
  for (const int p : params.patch_sizes)
  {
    // Boundaries written out independently of subRegionBoundaries(): round(k p / n), halves up.
    std::vector<int> b;
    for (int k = 0; k <= n; ++k)
    {
      b.push_back(static_cast<int>(std::floor(static_cast<double>(k) * p / n + 0.5)));
    }
    const int left = cx - p / 2;
    const int top = cy - p / 2;
    for (int r = 0; r < n; ++r)
    {
      for (int c = 0; c < n; ++c)
      {
        for (const Channel ch : kAllChannels)
        {
          d.push_back(static_cast<double>(
              bruteBoxSum(image, ch, left + b[c], top + b[r], left + b[c + 1], top + b[r + 1])));
        }
      }
    }
  }
  double norm2 = 0.0;
  for (const double v : d)
  {
    norm2 += v * v;
  }
  if (norm2 > 0.0)
  {
    for (double& v : d)
    {
      v /= std::sqrt(norm2);
    }
  }
  return d;
}

cv::KeyPoint at(int x, int y)
{
  return cv::KeyPoint(static_cast<float>(x), static_cast<float>(y), 7.0f);
}

/// Random keypoints that are allowed (>= border from every edge).
std::vector<cv::KeyPoint> randomKeypoints(cv::Size size, int border, int count, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ux(border, size.width - 1 - border);
  std::uniform_int_distribution<int> uy(border, size.height - 1 - border);
  std::vector<cv::KeyPoint> keypoints;
  for (int i = 0; i < count; ++i)
  {
    const int x = ux(rng);
    const int y = uy(rng);
    keypoints.push_back(at(x, y));
  }
  return keypoints;
}

double rowNorm(const cv::Mat& descriptors, int row)
{
  return cv::norm(descriptors.row(row), cv::NORM_L2);
}

TEST(MsdParams, DefaultsAreValidAndBadValuesAreNamed)
{
  EXPECT_EQ(MsdParams().validate(), "");
  MsdParams p;
  p.patch_sizes = {};
  EXPECT_NE(p.validate().find("empty"), std::string::npos);
  p.patch_sizes = { 9, 16, 25 };
  EXPECT_NE(p.validate().find("patch_sizes[1] = 16"), std::string::npos);
  p.patch_sizes = { 1, 9 };
  EXPECT_NE(p.validate().find(">= 3"), std::string::npos);
  p.patch_sizes = { 9, 25, 15 };
  EXPECT_NE(p.validate().find("ascending"), std::string::npos);
  p.patch_sizes = { 9, 9 };
  EXPECT_NE(p.validate().find("ascending"), std::string::npos);
  p.patch_sizes = { 9, 15, 25 };
  p.sub_regions = 0;
  EXPECT_NE(p.validate().find("sub_regions"), std::string::npos);
  p.sub_regions = 10;
  EXPECT_NE(p.validate().find("sub_regions"), std::string::npos);
  p.sub_regions = 9;
  EXPECT_EQ(p.validate(), "");
}

TEST(MsdDescriptor, DimensionAndBorder)
{
  const MsdDescriptor standard{ MsdParams() };
  EXPECT_EQ(standard.dimension(), 108);
  EXPECT_EQ(standard.borderPx(), 13);
  MsdParams p;
  p.patch_sizes = { 5, 7 };
  p.sub_regions = 2;
  const MsdDescriptor small(p);
  EXPECT_EQ(small.dimension(), 2 * 2 * 2 * 4);
  EXPECT_EQ(small.borderPx(), 4);
}

TEST(MsdDescriptor, SubRegionBoundaries)
{
  EXPECT_EQ(MsdDescriptor::subRegionBoundaries(25, 3), (std::vector<int>{ 0, 8, 17, 25 }));  // 8 | 9 | 8
  EXPECT_EQ(MsdDescriptor::subRegionBoundaries(9, 3), (std::vector<int>{ 0, 3, 6, 9 }));
  EXPECT_EQ(MsdDescriptor::subRegionBoundaries(15, 3), (std::vector<int>{ 0, 5, 10, 15 }));
  EXPECT_EQ(MsdDescriptor::subRegionBoundaries(7, 1), (std::vector<int>{ 0, 7 }));
  EXPECT_EQ(MsdDescriptor::subRegionBoundaries(5, 5), (std::vector<int>{ 0, 1, 2, 3, 4, 5 }));
  EXPECT_EQ(MsdDescriptor::subRegionBoundaries(5, 2), (std::vector<int>{ 0, 3, 5 }));  // tie 2.5 rounds up
  EXPECT_EQ(MsdDescriptor::subRegionBoundaries(11, 4), (std::vector<int>{ 0, 3, 6, 8, 11 }));
  // Odd sides with an odd split have no ties, so the split is symmetric about the centre.
  for (int p = 3; p <= 41; p += 2)
  {
    for (int n = 1; n <= p; n += 2)
    {
      const std::vector<int> b = MsdDescriptor::subRegionBoundaries(p, n);
      for (int k = 0; k <= n; ++k)
      {
        EXPECT_EQ(b[k] + b[n - k], p) << "p=" << p << " n=" << n << " k=" << k;
        if (k > 0)
        {
          EXPECT_GT(b[k], b[k - 1]) << "empty sub-region, p=" << p << " n=" << n;
        }
      }
    }
  }
}

TEST(MsdDescriptor, BoxSumsMatchBruteForce)
{
  const cv::Size sizes[] = { { 1, 1 }, { 2, 3 }, { 3, 2 }, { 5, 7 }, { 9, 4 }, { 37, 53 }, { 121, 97 } };
  std::mt19937 rng(7);
  MsdDescriptor msd{ MsdParams() };
  unsigned seed = 1;
  for (const cv::Size& size : sizes)
  {
    const cv::Mat image = randomImage(size.height, size.width, seed++);
    ASSERT_TRUE(msd.computeIntegralImages(image));
    ASSERT_EQ(msd.imageSize(), size);
    std::uniform_int_distribution<int> ux(0, size.width);
    std::uniform_int_distribution<int> uy(0, size.height);
    for (int trial = 0; trial < 200; ++trial)
    {
      int x0 = ux(rng);
      int x1 = ux(rng);
      int y0 = uy(rng);
      int y1 = uy(rng);
      if (trial == 0)
      {
        x0 = 0, y0 = 0, x1 = size.width, y1 = size.height;  // the whole image, edges included
      }
      if (x0 > x1)
      {
        std::swap(x0, x1);
      }
      if (y0 > y1)
      {
        std::swap(y0, y1);
      }
      for (const Channel ch : kAllChannels)
      {
        ASSERT_EQ(msd.boxSum(ch, x0, y0, x1, y1), bruteBoxSum(image, ch, x0, y0, x1, y1))
            << size << " channel " << static_cast<int>(ch) << " rect [" << x0 << "," << x1 << ") x [" << y0 << ","
            << y1 << ")";
      }
    }
  }
}

TEST(MsdDescriptor, IntegralImagesMatchCvIntegralOfGradientImages)
{
  // Widths around the 8-pixel SIMD blocks, plus a ROI (non-continuous) input.
  const cv::Mat big = randomImage(60, 80, 11);
  const cv::Mat inputs[] = { randomImage(20, 10, 3), randomImage(17, 11, 4), randomImage(9, 18, 5),
                             randomImage(31, 33, 6), big(cv::Rect(5, 7, 41, 29)) };
  MsdDescriptor msd{ MsdParams() };
  for (const cv::Mat& image : inputs)
  {
    ASSERT_TRUE(msd.computeIntegralImages(image));
    for (const Channel ch : kAllChannels)
    {
      // cv::integral takes 16S input only with 64F sums (exact here).
      cv::Mat gradient(image.size(), CV_16SC1);
      for (int y = 0; y < image.rows; ++y)
      {
        for (int x = 0; x < image.cols; ++x)
        {
          gradient.at<int16_t>(y, x) = static_cast<int16_t>(bruteGradient(image, ch, x, y));
        }
      }
      cv::Mat reference;
      cv::integral(gradient, reference, CV_64F);
      for (int y = 0; y <= image.rows; ++y)
      {
        for (int x = 0; x <= image.cols; ++x)
        {
          ASSERT_EQ(msd.boxSum(ch, 0, 0, x, y), reference.at<double>(y, x))
              << image.size() << " channel " << static_cast<int>(ch) << " at (" << x << "," << y << ")";
        }
      }
    }
  }
}

TEST(MsdDescriptor, LargestSumsAreExactOnAKittiSizedImage)
{
  // Columns 0,0,255,255,... give |dx| = 255 almost everywhere: close to the largest sums int32 must hold.
  cv::Mat image(375, 1242, CV_8UC1);
  for (int x = 0; x < image.cols; ++x)
  {
    image.col(x).setTo((x / 2) % 2 == 0 ? 0 : 255);
  }
  MsdDescriptor msd{ MsdParams() };
  ASSERT_TRUE(msd.computeIntegralImages(image));
  EXPECT_EQ(msd.boxSum(Channel::AbsDx, 0, 0, 1242, 375), bruteBoxSum(image, Channel::AbsDx, 0, 0, 1242, 375));
  EXPECT_EQ(msd.boxSum(Channel::AbsDx, 0, 0, 1242, 375), 255LL * 1240 * 373);
  EXPECT_EQ(msd.boxSum(Channel::Dx, 0, 0, 1242, 375), bruteBoxSum(image, Channel::Dx, 0, 0, 1242, 375));
  EXPECT_EQ(msd.boxSum(Channel::Dy, 0, 0, 1242, 375), 0);
}

TEST(MsdDescriptor, EveryComponentMatchesBruteForce)
{
  MsdParams odd_split;
  odd_split.patch_sizes = { 3, 7, 11, 21 };
  odd_split.sub_regions = 2;
  MsdParams fine;
  fine.patch_sizes = { 5, 13 };
  fine.sub_regions = 5;
  const MsdParams all[] = { MsdParams(), odd_split, fine };
  const cv::Mat image = randomImage(70, 90, 21);
  for (const MsdParams& params : all)
  {
    MsdDescriptor msd(params);
    ASSERT_TRUE(msd.computeIntegralImages(image));
    std::vector<cv::KeyPoint> keypoints = randomKeypoints(image.size(), msd.borderPx(), 40, 5);
    // The extreme allowed positions.
    const int b = msd.borderPx();
    keypoints.push_back(at(b, b));
    keypoints.push_back(at(image.cols - 1 - b, image.rows - 1 - b));
    cv::Mat descriptors;
    msd.describe(keypoints, descriptors);
    ASSERT_EQ(descriptors.rows, static_cast<int>(keypoints.size()));
    ASSERT_EQ(descriptors.cols, msd.dimension());
    ASSERT_EQ(descriptors.type(), CV_32F);
    for (size_t i = 0; i < keypoints.size(); ++i)
    {
      const std::vector<double> expected =
          bruteDescriptor(image, static_cast<int>(keypoints[i].pt.x), static_cast<int>(keypoints[i].pt.y), params);
      ASSERT_EQ(static_cast<int>(expected.size()), msd.dimension());
      for (int j = 0; j < msd.dimension(); ++j)
      {
        ASSERT_NEAR(descriptors.at<float>(static_cast<int>(i), j), expected[j], 1e-6)
            << "keypoint " << i << " component " << j << " of " << params.patch_sizes.size() << " scales, n "
            << params.sub_regions;
      }
    }
  }
}

TEST(MsdDescriptor, LayoutOnARamp)
{
  // I = 3x: dx = 6 everywhere inside, dy = 0. So every (dy, |dy|) is 0, dx equals |dx|,
  // and a sub-region's entry is proportional to its pixel count.
  cv::Mat image(60, 80, CV_8UC1);
  for (int x = 0; x < image.cols; ++x)
  {
    image.col(x).setTo(3 * x);
  }
  MsdDescriptor msd{ MsdParams() };
  ASSERT_TRUE(msd.computeIntegralImages(image));
  cv::Mat d;
  msd.describe({ at(40, 30) }, d);
  const int widths[3][3] = { { 3, 3, 3 }, { 5, 5, 5 }, { 8, 9, 8 } };
  const float unit = d.at<float>(0, 0) / 9.0f;  // scale 0, sub-region (0, 0): 3 x 3 px
  ASSERT_GT(unit, 0.0f);
  for (int s = 0; s < 3; ++s)
  {
    for (int r = 0; r < 3; ++r)
    {
      for (int c = 0; c < 3; ++c)
      {
        const int base = ((s * 3 + r) * 3 + c) * 4;
        EXPECT_NEAR(d.at<float>(0, base + 0), unit * widths[s][r] * widths[s][c], 1e-6) << s << r << c;
        EXPECT_EQ(d.at<float>(0, base + 1), 0.0f);
        EXPECT_EQ(d.at<float>(0, base + 2), d.at<float>(0, base + 0));
        EXPECT_EQ(d.at<float>(0, base + 3), 0.0f);
      }
    }
  }
  // The transposed ramp puts the signal in dy and |dy| instead.
  cv::Mat transposed = image(cv::Rect(0, 0, 60, 60)).t();
  ASSERT_TRUE(msd.computeIntegralImages(transposed));
  msd.describe({ at(30, 30) }, d);
  for (int j = 0; j < msd.dimension(); j += 4)
  {
    EXPECT_EQ(d.at<float>(0, j + 0), 0.0f);
    EXPECT_GT(d.at<float>(0, j + 1), 0.0f);
    EXPECT_EQ(d.at<float>(0, j + 3), d.at<float>(0, j + 1));
  }
}

TEST(MsdDescriptor, NormIsOneOnRandomImages)
{
  MsdDescriptor msd{ MsdParams() };
  for (unsigned seed = 30; seed < 35; ++seed)
  {
    const cv::Mat image = randomImage(100, 150, seed);
    ASSERT_TRUE(msd.computeIntegralImages(image));
    cv::Mat descriptors;
    msd.describe(randomKeypoints(image.size(), msd.borderPx(), 100, seed), descriptors);
    for (int i = 0; i < descriptors.rows; ++i)
    {
      ASSERT_NEAR(rowNorm(descriptors, i), 1.0, 1e-5);
    }
  }
}

TEST(MsdDescriptor, PatchWithoutGradientGivesZeroVector)
{
  // Uniform around (40, 40) but textured elsewhere.
  cv::Mat image = randomImage(80, 120, 9);
  image(cv::Rect(20, 20, 41, 41)).setTo(77);
  MsdDescriptor msd{ MsdParams() };
  ASSERT_TRUE(msd.computeIntegralImages(image));
  cv::Mat d;
  msd.describe({ at(40, 40), at(90, 40) }, d);
  for (int j = 0; j < d.cols; ++j)
  {
    ASSERT_EQ(d.at<float>(0, j), 0.0f) << j;
  }
  EXPECT_NEAR(rowNorm(d, 1), 1.0, 1e-5);
  EXPECT_TRUE(cv::checkRange(d));  // no NaN
}

TEST(MsdDescriptor, KeypointsTooCloseToTheEdgeGetZeroRows)
{
  const cv::Mat image = randomImage(60, 70, 13);
  MsdDescriptor msd{ MsdParams() };
  ASSERT_TRUE(msd.computeIntegralImages(image));
  const int b = msd.borderPx();
  const std::vector<cv::KeyPoint> keypoints = { at(b - 1, 30),       at(30, b - 1),          at(70 - b, 30),
                                                at(30, 60 - b),      at(-5, -5),             at(500, 30),
                                                at(b, b),            at(69 - b, 59 - b) };
  cv::Mat d;
  msd.describe(keypoints, d);
  ASSERT_EQ(d.rows, 8);
  for (int i = 0; i < 6; ++i)
  {
    EXPECT_EQ(cv::countNonZero(d.row(i)), 0) << "keypoint " << i;
  }
  EXPECT_NEAR(rowNorm(d, 6), 1.0, 1e-5);
  EXPECT_NEAR(rowNorm(d, 7), 1.0, 1e-5);
}

TEST(MsdDescriptor, NoImageGivesZeroRows)
{
  MsdDescriptor msd{ MsdParams() };
  cv::Mat d;
  msd.describe({ at(20, 20) }, d);
  ASSERT_EQ(d.rows, 1);
  EXPECT_EQ(cv::countNonZero(d), 0);

  ASSERT_TRUE(msd.computeIntegralImages(randomImage(50, 50, 1)));
  EXPECT_FALSE(msd.computeIntegralImages(cv::Mat()));
  EXPECT_EQ(msd.imageSize(), cv::Size());
  msd.describe({ at(20, 20) }, d);
  EXPECT_EQ(cv::countNonZero(d), 0);

  EXPECT_FALSE(msd.computeIntegralImages(cv::Mat(50, 50, CV_8UC3, cv::Scalar::all(9))));
  msd.describe({ at(20, 20) }, d);
  EXPECT_EQ(cv::countNonZero(d), 0);

  msd.describe({}, d);
  EXPECT_EQ(d.rows, 0);
}

TEST(MsdDescriptor, SubPixelPositionsUseTheNearestPixel)
{
  const cv::Mat image = randomImage(60, 60, 17);
  MsdDescriptor msd{ MsdParams() };
  ASSERT_TRUE(msd.computeIntegralImages(image));
  cv::Mat d;
  msd.describe({ cv::KeyPoint(30.4f, 26.6f, 7.0f), at(30, 27) }, d);
  EXPECT_EQ(cv::norm(d.row(0), d.row(1), cv::NORM_INF), 0.0);
}

TEST(MsdDescriptor, ShiftedPatchGivesTheSameDescriptor)
{
  const cv::Mat image = randomImage(80, 100, 23);
  MsdDescriptor msd{ MsdParams() };
  ASSERT_TRUE(msd.computeIntegralImages(image));
  const std::vector<cv::KeyPoint> keypoints = randomKeypoints(image.size(), msd.borderPx(), 30, 3);
  cv::Mat original;
  msd.describe(keypoints, original);

  const cv::Point shifts[] = { { 7, 3 }, { 1, 0 }, { 0, 12 }, { 31, 17 } };
  for (const cv::Point& shift : shifts)
  {
    // The image pasted into a larger, different background at the offset.
    cv::Mat shifted = randomImage(image.rows + 40, image.cols + 40, 99);
    image.copyTo(shifted(cv::Rect(shift.x, shift.y, image.cols, image.rows)));
    MsdDescriptor other{ MsdParams() };
    ASSERT_TRUE(other.computeIntegralImages(shifted));
    std::vector<cv::KeyPoint> moved = keypoints;
    for (cv::KeyPoint& kp : moved)
    {
      kp.pt += cv::Point2f(shift);
    }
    cv::Mat d;
    other.describe(moved, d);
    EXPECT_EQ(cv::norm(original, d, cv::NORM_INF), 0.0) << "shift " << shift;
  }
}

TEST(MsdDescriptor, ContrastInvariance)
{
  // Even grey levels up to 170, so I * 1.5 is exact and below 255: all sums scale by exactly 1.5.
  cv::Mat image = randomImage(70, 70, 29, 85) * 2;
  cv::Mat brighter;
  image.convertTo(brighter, CV_8U, 1.5);
  ASSERT_EQ(brighter.at<uchar>(10, 10), image.at<uchar>(10, 10) * 3 / 2);
  MsdDescriptor a{ MsdParams() };
  MsdDescriptor b{ MsdParams() };
  ASSERT_TRUE(a.computeIntegralImages(image));
  ASSERT_TRUE(b.computeIntegralImages(brighter));
  const std::vector<cv::KeyPoint> keypoints = randomKeypoints(image.size(), a.borderPx(), 50, 8);
  cv::Mat da, db;
  a.describe(keypoints, da);
  b.describe(keypoints, db);
  EXPECT_LE(cv::norm(da, db, cv::NORM_INF), 1e-6);
  EXPECT_GT(cv::norm(da, cv::NORM_INF), 0.0);
}

TEST(MsdDescriptor, BuffersAreReusedWithoutStaleData)
{
  const cv::Mat small = randomImage(40, 50, 41);
  const cv::Mat large = randomImage(90, 120, 42);
  MsdDescriptor reused{ MsdParams() };
  MsdDescriptor fresh{ MsdParams() };
  const std::vector<cv::KeyPoint> keypoints = randomKeypoints(small.size(), reused.borderPx(), 20, 1);
  ASSERT_TRUE(reused.computeIntegralImages(large));
  ASSERT_TRUE(reused.computeIntegralImages(small));
  ASSERT_TRUE(fresh.computeIntegralImages(small));
  cv::Mat a, b;
  reused.describe(keypoints, a);
  fresh.describe(keypoints, b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(MsdDescriptor, RealImageMatchesBruteForce)
{
  const char* data = std::getenv("MSD_VO_DATA");
  if (data == nullptr)
  {
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data): skipping the KITTI check";
  }
  const std::string path = std::string(data) + "/kitti_raw_0001/image_0/000000.png";
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty()) << "cannot read " << path;
  MsdDescriptor msd{ MsdParams() };
  ASSERT_TRUE(msd.computeIntegralImages(image));
  const std::vector<cv::KeyPoint> keypoints = randomKeypoints(image.size(), msd.borderPx(), 30, 77);
  cv::Mat d;
  msd.describe(keypoints, d);
  for (size_t i = 0; i < keypoints.size(); ++i)
  {
    const std::vector<double> expected = bruteDescriptor(image, static_cast<int>(keypoints[i].pt.x),
                                                         static_cast<int>(keypoints[i].pt.y), MsdParams());
    for (int j = 0; j < msd.dimension(); ++j)
    {
      ASSERT_NEAR(d.at<float>(static_cast<int>(i), j), expected[j], 1e-6) << "keypoint " << i << " component " << j;
    }
  }
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian: the binary brings its own main.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
