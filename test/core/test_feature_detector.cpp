#include "msd_vo/core/feature_detector.h"

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{

/// Blurred noise: plenty of FAST corners of all strengths.
cv::Mat texturedImage(int rows, int cols, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(0, 255);
  cv::Mat image(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y)
  {
    for (int x = 0; x < cols; ++x)
    {
      image.at<uchar>(y, x) = static_cast<uchar>(grey(rng));
    }
  }
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  return image;
}

std::vector<int> countPerCell(const DetectionGrid& grid, const std::vector<cv::KeyPoint>& corners)
{
  std::vector<int> counts(static_cast<size_t>(grid.cellCount()), 0);
  for (const cv::KeyPoint& kp : corners)
  {
    ++counts[grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y))];
  }
  return counts;
}

bool sameCorners(const std::vector<cv::KeyPoint>& a, const std::vector<cv::KeyPoint>& b)
{
  if (a.size() != b.size())
  {
    return false;
  }
  for (size_t i = 0; i < a.size(); ++i)
  {
    if (a[i].pt != b[i].pt || a[i].response != b[i].response)
    {
      return false;
    }
  }
  return true;
}

TEST(DetectorParams, DefaultsAreValidAndBadValuesAreNamed)
{
  EXPECT_EQ(DetectorParams().validate(), "");
  DetectorParams p;
  p.fast_threshold = 0;
  EXPECT_NE(p.validate().find("fast_threshold"), std::string::npos);
  p = DetectorParams();
  p.fast_threshold_low = p.fast_threshold + 1;
  EXPECT_NE(p.validate().find("fast_threshold_low"), std::string::npos);
  p = DetectorParams();
  p.cell_size_px = 0;
  EXPECT_NE(p.validate().find("cell_size_px"), std::string::npos);
  p = DetectorParams();
  p.max_corners_per_cell = 0;
  EXPECT_NE(p.validate().find("max_corners_per_cell"), std::string::npos);
  p = DetectorParams();
  p.min_corners_per_cell = p.max_corners_per_cell + 1;
  EXPECT_NE(p.validate().find("min_corners_per_cell"), std::string::npos);
  p.min_corners_per_cell = -1;
  EXPECT_NE(p.validate().find("min_corners_per_cell"), std::string::npos);
}

TEST(DetectionGrid, CellsTileTheRegionExactly)
{
  const DetectionGrid grid(cv::Size(1242, 375), 13, 40);
  EXPECT_EQ(grid.region, cv::Rect(13, 13, 1216, 349));
  EXPECT_EQ(grid.columns, 30);  // round(1216 / 40)
  EXPECT_EQ(grid.rows, 9);      // round(349 / 40)
  int area = 0;
  int min_width = 1 << 30, max_width = 0, min_height = 1 << 30, max_height = 0;
  for (int c = 0; c < grid.cellCount(); ++c)
  {
    const cv::Rect cell = grid.cellRect(c);
    area += cell.area();
    min_width = std::min(min_width, cell.width);
    max_width = std::max(max_width, cell.width);
    min_height = std::min(min_height, cell.height);
    max_height = std::max(max_height, cell.height);
    EXPECT_EQ(cell & grid.region, cell);
    // cellIndex agrees with cellRect at the cell's corners.
    EXPECT_EQ(grid.cellIndex(cell.x, cell.y), c);
    EXPECT_EQ(grid.cellIndex(cell.x + cell.width - 1, cell.y + cell.height - 1), c);
  }
  EXPECT_EQ(area, grid.region.area());  // with the corner checks above: no overlap, no gap
  EXPECT_LE(max_width - min_width, 1);
  EXPECT_LE(max_height - min_height, 1);

  EXPECT_EQ(DetectionGrid(cv::Size(26, 100), 13, 40).cellCount(), 0);
  const DetectionGrid tiny(cv::Size(27, 27), 13, 40);
  EXPECT_EQ(tiny.cellCount(), 1);
  EXPECT_EQ(tiny.cellRect(0), cv::Rect(13, 13, 1, 1));
}

TEST(FeatureDetector, EmptyUniformAndTooSmallImagesGiveNoCorners)
{
  FeatureDetector detector{ DetectorParams() };
  std::vector<cv::KeyPoint> corners(5);  // stale content must be cleared
  detector.detect(cv::Mat(), 13, corners);
  EXPECT_TRUE(corners.empty());
  detector.detect(cv::Mat(375, 1242, CV_8UC1, cv::Scalar(128)), 13, corners);
  EXPECT_TRUE(corners.empty());
  detector.detect(cv::Mat(375, 1242, CV_8UC1, cv::Scalar(0)), 0, corners);
  EXPECT_TRUE(corners.empty());
  const cv::Mat textured = texturedImage(60, 60, 1);
  detector.detect(textured(cv::Rect(0, 0, 26, 26)), 13, corners);
  EXPECT_TRUE(corners.empty());
  detector.detect(textured(cv::Rect(0, 0, 1, 1)), 0, corners);
  EXPECT_TRUE(corners.empty());
  cv::Mat colour;
  cv::cvtColor(textured, colour, cv::COLOR_GRAY2BGR);
  detector.detect(colour, 13, corners);
  EXPECT_TRUE(corners.empty());
  detector.detect(textured, 13, corners);  // sanity: the same texture in grey does give corners
  EXPECT_FALSE(corners.empty());
}

TEST(FeatureDetector, CornersRespectTheBorder)
{
  const cv::Mat image = texturedImage(120, 160, 2);
  DetectorParams params;  // dense corners, so that the border columns are populated
  params.fast_threshold = 10;
  params.max_corners_per_cell = 1000;
  FeatureDetector detector(params);
  std::vector<cv::KeyPoint> corners;
  for (const int border : { 0, 3, 4, 13, 20 })
  {
    detector.detect(image, border, corners);
    ASSERT_FALSE(corners.empty());
    int at_min_x = 0;
    for (const cv::KeyPoint& kp : corners)
    {
      ASSERT_GE(kp.pt.x, border);
      ASSERT_GE(kp.pt.y, border);
      ASSERT_LE(kp.pt.x, image.cols - 1 - border);
      ASSERT_LE(kp.pt.y, image.rows - 1 - border);
      ASSERT_EQ(kp.pt.x, static_cast<int>(kp.pt.x));  // integer positions
      ASSERT_EQ(kp.pt.y, static_cast<int>(kp.pt.y));
      ASSERT_GT(kp.response, 0.0f);
      at_min_x += static_cast<int>(kp.pt.x) == std::max(border, 3);
    }
    // FAST never reports the 3 px next to the image edge; otherwise the limit is the border.
    EXPECT_GT(at_min_x, 0) << "border " << border;
  }
}

TEST(FeatureDetector, CapPerCellKeepsTheStrongest)
{
  const cv::Mat image = texturedImage(200, 300, 3);
  DetectorParams params;
  params.min_corners_per_cell = 0;  // no re-detection: the reference is one FAST pass
  params.fast_threshold = 20;
  params.cell_size_px = 50;
  params.max_corners_per_cell = 4;
  const int border = 13;
  FeatureDetector detector(params);
  std::vector<cv::KeyPoint> corners;
  detector.detect(image, border, corners);
  const DetectionGrid grid(image.size(), border, params.cell_size_px);

  // Reference: FAST on the region padded by 3 px, per cell sorted by score.
  const cv::Rect padded(border - 3, border - 3, grid.region.width + 6, grid.region.height + 6);
  std::vector<cv::KeyPoint> all;
  cv::FAST(image(padded), all, params.fast_threshold, true, cv::FastFeatureDetector::TYPE_9_16);
  std::map<int, std::vector<float>> scores;
  for (cv::KeyPoint& kp : all)
  {
    kp.pt += cv::Point2f(static_cast<float>(padded.x), static_cast<float>(padded.y));
    scores[grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y))].push_back(kp.response);
  }
  const std::vector<int> counts = countPerCell(grid, corners);
  int full_cells = 0;
  for (int c = 0; c < grid.cellCount(); ++c)
  {
    std::vector<float>& s = scores[c];
    ASSERT_EQ(counts[c], std::min<int>(static_cast<int>(s.size()), params.max_corners_per_cell)) << "cell " << c;
    full_cells += static_cast<int>(s.size()) > params.max_corners_per_cell;
    std::sort(s.begin(), s.end(), std::greater<float>());
    // The kept corners carry the top scores of the cell.
    std::vector<float> kept;
    for (const cv::KeyPoint& kp : corners)
    {
      if (grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y)) == c)
      {
        kept.push_back(kp.response);
      }
    }
    for (size_t k = 0; k < kept.size(); ++k)
    {
      EXPECT_EQ(kept[k], s[k]) << "cell " << c << " rank " << k;
    }
  }
  EXPECT_GT(full_cells, grid.cellCount() / 2) << "the test image should saturate most cells";
}

TEST(FeatureDetector, OutputOrderIsCellsThenStrongestFirst)
{
  const cv::Mat image = texturedImage(150, 200, 4);
  FeatureDetector detector{ DetectorParams() };
  std::vector<cv::KeyPoint> corners;
  detector.detect(image, 13, corners);
  const DetectionGrid grid(image.size(), 13, detector.params().cell_size_px);
  ASSERT_GT(corners.size(), 10u);
  for (size_t i = 1; i < corners.size(); ++i)
  {
    const int prev = grid.cellIndex(static_cast<int>(corners[i - 1].pt.x), static_cast<int>(corners[i - 1].pt.y));
    const int cur = grid.cellIndex(static_cast<int>(corners[i].pt.x), static_cast<int>(corners[i].pt.y));
    ASSERT_LE(prev, cur);
    if (prev == cur)
    {
      ASSERT_GE(corners[i - 1].response, corners[i].response);
    }
  }
}

TEST(FeatureDetector, LowTextureCellsAreRedetected)
{
  // Background 100. Left half: bright dots (contrast 100, above the high
  // threshold 30). Right half: faint dots (contrast 15, between the low
  // threshold 10 and the high one), except a band of cells left empty.
  // Single-pixel dots, because FAST's non-maximum suppression drops plateaus of
  // equal scores (the corners of a flat square), which real images hardly have.
  cv::Mat image(240, 480, CV_8UC1, cv::Scalar(100));
  DetectorParams params;
  params.cell_size_px = 40;
  params.min_corners_per_cell = 3;  // re-detection is off by default
  const int border = 13;
  const DetectionGrid grid(image.size(), border, params.cell_size_px);
  std::vector<bool> faint(static_cast<size_t>(grid.cellCount()), false);
  std::vector<bool> empty(static_cast<size_t>(grid.cellCount()), false);
  for (int c = 0; c < grid.cellCount(); ++c)
  {
    const cv::Rect cell = grid.cellRect(c);
    const bool right = cell.x > image.cols / 2;
    if (right && c / grid.columns == 2)
    {
      empty[c] = true;  // no structure at all
      continue;
    }
    faint[c] = right;
    const uchar value = right ? 115 : 200;
    for (int k = 0; k < 16; ++k)  // 4 x 4 dots, 8 px apart
    {
      image.at<uchar>(cell.y + 6 + (k / 4) * 8, cell.x + 6 + (k % 4) * 8) = value;
    }
  }
  FeatureDetector detector(params);
  std::vector<cv::KeyPoint> corners;
  detector.detect(image, border, corners);
  std::vector<int> counts = countPerCell(grid, corners);
  int faint_cells = 0;
  for (int c = 0; c < grid.cellCount(); ++c)
  {
    if (faint[c])
    {
      ++faint_cells;
      EXPECT_GT(counts[c], 0) << "faint cell " << c << " got no corner";
    }
    else if (empty[c])
    {
      EXPECT_EQ(counts[c], 0) << "structureless cell " << c;
    }
    else
    {
      EXPECT_GE(counts[c], params.min_corners_per_cell) << "bright cell " << c;
    }
  }
  ASSERT_GT(faint_cells, 5);
  // Cells that had enough corners keep only high-threshold ones.
  for (const cv::KeyPoint& kp : corners)
  {
    const int c = grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y));
    if (!faint[c])
    {
      EXPECT_GE(kp.response, params.fast_threshold);
    }
  }

  // Without re-detection the faint cells stay empty: the test above does depend on it.
  params.min_corners_per_cell = 0;
  FeatureDetector no_redetect(params);
  no_redetect.detect(image, border, corners);
  counts = countPerCell(grid, corners);
  for (int c = 0; c < grid.cellCount(); ++c)
  {
    if (faint[c])
    {
      EXPECT_EQ(counts[c], 0) << "faint cell " << c;
    }
  }
}

TEST(FeatureDetector, RedetectionSeesCornersOnCellEdges)
{
  // Faint dots only (every cell is re-detected), on the first column and the
  // last row of each cell: found only if FAST runs on the cell padded by 3 px.
  cv::Mat image(200, 300, CV_8UC1, cv::Scalar(100));
  DetectorParams params;
  params.min_corners_per_cell = 3;  // re-detection is off by default
  const int border = 13;
  const DetectionGrid grid(image.size(), border, params.cell_size_px);
  std::vector<cv::Point> dots;
  for (int c = 0; c < grid.cellCount(); ++c)
  {
    const cv::Rect cell = grid.cellRect(c);
    dots.emplace_back(cell.x, cell.y + cell.height / 2);
    dots.emplace_back(cell.x + cell.width / 2, cell.y + cell.height - 1);
  }
  for (const cv::Point& dot : dots)
  {
    image.at<uchar>(dot) = 115;
  }
  FeatureDetector detector(params);
  std::vector<cv::KeyPoint> corners;
  detector.detect(image, border, corners);
  EXPECT_EQ(corners.size(), dots.size());
  for (const cv::Point& dot : dots)
  {
    const bool found = std::any_of(corners.begin(), corners.end(), [&](const cv::KeyPoint& kp) {
      return static_cast<int>(kp.pt.x) == dot.x && static_cast<int>(kp.pt.y) == dot.y;
    });
    EXPECT_TRUE(found) << "dot at " << dot;
  }
}

/// Fraction of @p a's corners that @p b has at the same pixel.
double sharedFraction(const std::vector<cv::KeyPoint>& a, const std::vector<cv::KeyPoint>& b)
{
  std::set<std::pair<int, int>> in_b;
  for (const cv::KeyPoint& k : b)
    in_b.insert({ static_cast<int>(k.pt.x), static_cast<int>(k.pt.y) });
  std::size_t shared = 0;
  for (const cv::KeyPoint& k : a)
    shared += in_b.count({ static_cast<int>(k.pt.x), static_cast<int>(k.pt.y) });
  return a.empty() ? 0.0 : static_cast<double>(shared) / a.size();
}

// An exposure step (the image times 0.7): absolute thresholds lose the corners whose contrast falls
// below them; thresholds relative to the mean grey find the same corners (up to the 8-bit rounding).
TEST(FeatureDetector, ThresholdsRelativeToTheMeanGreyFollowAnExposureStep)
{
  cv::Mat texture(240, 480, CV_32F);
  cv::RNG rng(5);
  rng.fill(texture, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.0);
  cv::normalize(texture, texture, 60.0, 180.0, cv::NORM_MINMAX);  // cells only partly full at threshold 30
  cv::Mat bright;
  cv::Mat dark;
  texture.convertTo(bright, CV_8U);
  texture.convertTo(dark, CV_8U, 0.7);
  const int border = 13;
  std::vector<cv::KeyPoint> bright_corners;
  std::vector<cv::KeyPoint> dark_corners;

  DetectorParams absolute;
  absolute.max_corners_per_cell = 7;
  FeatureDetector absolute_detector(absolute);
  absolute_detector.detect(bright, border, bright_corners);
  absolute_detector.detect(dark, border, dark_corners);
  const double absolute_shared = sharedFraction(bright_corners, dark_corners);

  DetectorParams relative = absolute;
  relative.threshold_reference_grey = cv::mean(bright)[0];  // the bright image keeps threshold 30
  FeatureDetector relative_detector(relative);
  std::vector<cv::KeyPoint> same_corners;
  relative_detector.detect(bright, border, same_corners);
  EXPECT_EQ(same_corners.size(), bright_corners.size()) << "at the reference grey the thresholds are the absolute ones";
  relative_detector.detect(dark, border, dark_corners);
  const double relative_shared = sharedFraction(bright_corners, dark_corners);
  std::printf("corners of the bright image found in the dark one: absolute %.2f, relative %.2f (%zu corners)\n",
              absolute_shared, relative_shared, bright_corners.size());
  ASSERT_GT(bright_corners.size(), 300u);
  EXPECT_LT(absolute_shared, 0.8);
  EXPECT_GT(relative_shared, 0.9);

  DetectorParams bad;
  bad.threshold_reference_grey = 300.0;
  EXPECT_NE(bad.validate().find("detector/threshold_reference_grey"), std::string::npos);
}

TEST(FeatureDetector, OutputIsDeterministic)
{
  const cv::Mat a = texturedImage(375, 1242, 5);
  const cv::Mat b = texturedImage(200, 300, 6);
  FeatureDetector first{ DetectorParams() };
  FeatureDetector second{ DetectorParams() };
  std::vector<cv::KeyPoint> ref, again, other;
  first.detect(a, 13, ref);
  ASSERT_GT(ref.size(), 100u);
  first.detect(b, 13, other);  // buffers reused with another size in between
  first.detect(a, 13, again);
  EXPECT_TRUE(sameCorners(ref, again));
  second.detect(a, 13, again);
  EXPECT_TRUE(sameCorners(ref, again));
}

TEST(FeatureDetector, RoiInputGivesRoiCoordinates)
{
  const cv::Mat image = texturedImage(200, 300, 7);
  const cv::Rect roi(40, 30, 200, 150);
  FeatureDetector detector{ DetectorParams() };
  std::vector<cv::KeyPoint> from_roi, from_copy;
  detector.detect(image(roi), 13, from_roi);
  detector.detect(image(roi).clone(), 13, from_copy);
  ASSERT_FALSE(from_roi.empty());
  EXPECT_TRUE(sameCorners(from_roi, from_copy));
}

TEST(FeatureDetector, KittiCountsAndSpread)
{
  const char* data = std::getenv("MSD_VO_DATA");
  if (data == nullptr)
  {
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data): skipping the KITTI check";
  }
  // Defaults (cap 7 per 40 px cell, no re-detection): about a thousand corners on most cells.
  // With re-detection of cells below 3 corners, the low-texture cells (sky, road) fill too.
  DetectorParams redetect;
  redetect.min_corners_per_cell = 3;
  FeatureDetector detector{ DetectorParams() };
  FeatureDetector redetector(redetect);
  for (const char* name : { "image_0/000000.png", "image_1/000053.png" })
  {
    const std::string path = std::string(data) + "/kitti_raw_0001/" + name;
    const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(image.empty()) << "cannot read " << path;
    const DetectionGrid grid(image.size(), 13, detector.params().cell_size_px);
    std::vector<cv::KeyPoint> corners;
    detector.detect(image, 13, corners);
    EXPECT_GE(corners.size(), 800u) << path;
    EXPECT_LE(corners.size(), 1500u) << path;
    std::vector<int> counts = countPerCell(grid, corners);
    long occupied = std::count_if(counts.begin(), counts.end(), [](int n) { return n > 0; });
    EXPECT_GE(occupied, grid.cellCount() * 6 / 10) << path << ": corners not spread over the image";
    const long occupied_default = occupied;

    redetector.detect(image, 13, corners);
    counts = countPerCell(grid, corners);
    occupied = std::count_if(counts.begin(), counts.end(), [](int n) { return n > 0; });
    EXPECT_GE(occupied, grid.cellCount() * 8 / 10) << path << ": re-detection did not reach the low-texture cells";
    EXPECT_GT(occupied, occupied_default) << path;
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
