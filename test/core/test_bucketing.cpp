// selectBuckets on hand-placed quads: which ones survive is worked out by hand.

#include "msd_vo/core/bucketing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <vector>

namespace msd_vo
{
namespace
{

/// Quads whose current left features sit at the given positions, with the given distances; the
/// quad index is stored in left_ref so that the output can be traced back.
struct Quads
{
  ImageFeatures left_cur;
  std::vector<QuadMatch> quads;

  void add(float x, float y, float distance)
  {
    const int index = static_cast<int>(quads.size());
    left_cur.keypoints.emplace_back(cv::Point2f(x, y), 7.0f);
    quads.push_back({ index, index, index, index, distance });
  }
};

std::vector<int> ids(const std::vector<QuadMatch>& quads)
{
  std::vector<int> out;
  for (const QuadMatch& q : quads)
    out.push_back(q.left_ref);
  return out;
}

const cv::Size kImage(200, 100);  // 4 x 2 blocks of 50 x 50 px with the default parameters

TEST(SelectBuckets, KeepsTheMostSimilarPerBlock)
{
  Quads q;
  // Block (0, 0): five quads.
  q.add(10, 10, 5.0f);   // 0
  q.add(20, 30, 1.0f);   // 1
  q.add(40, 40, 3.0f);   // 2
  q.add(49, 49, 2.0f);   // 3
  q.add(0, 0, 4.0f);     // 4
  // Block (1, 0) (x = 50 starts the second column): two quads, both kept.
  q.add(50, 0, 9.0f);    // 5
  q.add(99, 49, 8.0f);   // 6
  // Block (3, 1), the last one: three quads.
  q.add(199, 99, 0.5f);  // 7
  q.add(150, 50, 0.7f);  // 8
  q.add(160, 60, 0.6f);  // 9
  // Block (0, 1): one quad.
  q.add(10, 50, 7.0f);   // 10

  BucketingParams params;
  params.max_per_bucket = 2;
  std::vector<QuadMatch> selected;
  selectBuckets(q.quads, q.left_cur, kImage, params, selected);
  // Ordered by block (row-major), then by distance.
  EXPECT_EQ(ids(selected), (std::vector<int>{ 1, 3, 6, 5, 10, 7, 9 }));

  params.max_per_bucket = 1;
  selectBuckets(q.quads, q.left_cur, kImage, params, selected);
  EXPECT_EQ(ids(selected), (std::vector<int>{ 1, 6, 10, 7 }));
}

TEST(SelectBuckets, ZeroKeepsAllInTheirOrder)
{
  Quads q;
  for (int i = 0; i < 10; ++i)
    q.add(5.0f + i, 5.0f, 10.0f - i);
  BucketingParams params;
  params.max_per_bucket = 0;
  std::vector<QuadMatch> selected(3);  // the output is replaced, not appended to
  selectBuckets(q.quads, q.left_cur, kImage, params, selected);
  EXPECT_EQ(ids(selected), ids(q.quads));
}

TEST(SelectBuckets, EqualDistancesKeepTheLowerIndex)
{
  Quads q;
  q.add(10, 10, 1.0f);
  q.add(11, 10, 1.0f);
  q.add(12, 10, 1.0f);
  BucketingParams params;
  params.max_per_bucket = 2;
  std::vector<QuadMatch> selected;
  selectBuckets(q.quads, q.left_cur, kImage, params, selected);
  EXPECT_EQ(ids(selected), (std::vector<int>{ 0, 1 }));
}

TEST(SelectBuckets, RandomQuadsRespectTheCapAndKeepTheBest)
{
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> x(0.0f, 1241.0f);
  std::uniform_real_distribution<float> y(0.0f, 376.0f);
  std::uniform_real_distribution<float> d(0.0f, 2.0f);
  Quads q;
  for (int i = 0; i < 2000; ++i)
    q.add(x(rng), y(rng), d(rng));
  BucketingParams params;
  params.bucket_width_px = 64;
  params.bucket_height_px = 40;
  params.max_per_bucket = 3;
  std::vector<QuadMatch> selected;
  const cv::Size size(1241, 376);
  selectBuckets(q.quads, q.left_cur, size, params, selected);

  auto block = [&](int i) {
    const cv::Point2f& p = q.left_cur.keypoints[i].pt;
    return std::make_pair(static_cast<int>(p.y) / 40, static_cast<int>(p.x) / 64);
  };
  std::map<std::pair<int, int>, std::vector<float>> all;
  for (int i = 0; i < 2000; ++i)
    all[block(i)].push_back(q.quads[i].distance);
  std::map<std::pair<int, int>, std::vector<float>> kept;
  for (const QuadMatch& s : selected)
    kept[block(s.left_ref)].push_back(s.distance);

  std::size_t expected_total = 0;
  for (auto& entry : all)
  {
    std::vector<float>& distances = entry.second;
    std::sort(distances.begin(), distances.end());
    distances.resize(std::min<std::size_t>(distances.size(), 3));
    expected_total += distances.size();
    EXPECT_EQ(kept[entry.first], distances) << "block row " << entry.first.first << " col " << entry.first.second;
  }
  EXPECT_EQ(selected.size(), expected_total);
}

TEST(SelectBuckets, EmptyInputEmptyOutput)
{
  const Quads q;
  std::vector<QuadMatch> selected(2);
  selectBuckets(q.quads, q.left_cur, kImage, BucketingParams(), selected);
  EXPECT_TRUE(selected.empty());
}

TEST(BucketingParams, ValidateNamesTheBadField)
{
  EXPECT_EQ(BucketingParams().validate(), "");
  BucketingParams p;
  p.bucket_width_px = 0;
  EXPECT_NE(p.validate().find("bucketing/bucket_width_px"), std::string::npos);
  p = BucketingParams();
  p.max_per_bucket = -1;
  EXPECT_NE(p.validate().find("bucketing/max_per_bucket"), std::string::npos);
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
