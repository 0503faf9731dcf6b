// CircleMatcher on small hand-built feature sets: every expected pair is worked out by hand from
// the positions and the descriptor patterns below.

#include "msd_vo/core/circle_matcher.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

namespace msd_vo
{
namespace
{

constexpr int kDims = 108;  // MSD length with the default 3 scales x 3x3 sub-regions

/// A unit descriptor: axis @p axis, plus @p mix times axis @p second (when >= 0), plus uniform noise.
std::vector<float> pattern(int axis, std::mt19937& rng, float noise = 0.002f, int second = -1, float mix = 0.0f)
{
  std::uniform_real_distribution<float> jitter(-noise, noise);
  std::vector<float> d(kDims);
  for (float& v : d)
    v = jitter(rng);
  d[axis] += 1.0f;
  if (second >= 0)
    d[second] += mix;
  float norm = 0.0f;
  for (float v : d)
    norm += v * v;
  norm = std::sqrt(norm);
  for (float& v : d)
    v /= norm;
  return d;
}

/// Builds ImageFeatures one keypoint at a time.
class FeatureBuilder
{
public:
  FeatureBuilder& add(float x, float y, const std::vector<float>& descriptor)
  {
    features_.keypoints.emplace_back(cv::Point2f(x, y), 7.0f);
    rows_.push_back(descriptor);
    return *this;
  }

  ImageFeatures build() const
  {
    ImageFeatures out = features_;
    out.descriptors.create(static_cast<int>(rows_.size()), kDims, CV_32F);
    for (std::size_t i = 0; i < rows_.size(); ++i)
      std::copy(rows_[i].begin(), rows_[i].end(), out.descriptors.ptr<float>(static_cast<int>(i)));
    return out;
  }

private:
  ImageFeatures features_;
  std::vector<std::vector<float>> rows_;
};

std::vector<std::pair<int, int>> asPairs(const std::vector<StereoPair>& pairs)
{
  std::vector<std::pair<int, int>> out;
  for (const StereoPair& p : pairs)
    out.emplace_back(p.left, p.right);
  return out;
}

using Pairs = std::vector<std::pair<int, int>>;

std::vector<StereoPair> stereoMatches(const MatcherParams& params, const ImageFeatures& left,
                                      const ImageFeatures& right)
{
  CircleMatcher matcher(params);
  matcher.indexCurrentLeft(left);
  std::vector<StereoPair> pairs;
  matcher.matchStereo(right, pairs);
  return pairs;
}

// ---------------------------------------------------------------------------------------------
// Stereo matching
// ---------------------------------------------------------------------------------------------

TEST(CircleMatcherStereo, FindsTheCorrectPairsSortedByLeftIndex)
{
  std::mt19937 rng(1);
  // Three points on different rows, right features listed in another order than the left ones.
  const ImageFeatures left = FeatureBuilder()
                                 .add(300, 120, pattern(2, rng))
                                 .add(100, 50, pattern(0, rng))
                                 .add(200, 80, pattern(1, rng))
                                 .build();
  const ImageFeatures right = FeatureBuilder()
                                  .add(90, 50, pattern(0, rng))
                                  .add(280, 120.5f, pattern(2, rng))
                                  .add(185, 80, pattern(1, rng))
                                  .build();
  EXPECT_EQ(asPairs(stereoMatches(MatcherParams(), left, right)), (Pairs{ { 0, 1 }, { 1, 0 }, { 2, 2 } }));
}

TEST(CircleMatcherStereo, RejectsOtherRowsAndDisparitiesOutsideTheRange)
{
  std::mt19937 rng(2);
  MatcherParams params;  // max_row_difference_px 1, max_disparity_px 250
  // One left feature per pattern, each on its own row, so that a rejected candidate has no other
  // admissible left feature to fall back on.
  const ImageFeatures left = FeatureBuilder()
                                 .add(400, 20, pattern(0, rng))
                                 .add(400, 60, pattern(1, rng))
                                 .add(400, 100, pattern(2, rng))
                                 .add(400, 140, pattern(3, rng))
                                 .add(400, 180, pattern(4, rng))
                                 .add(400, 220, pattern(5, rng))
                                 .add(400, 260, pattern(6, rng))
                                 .build();
  const ImageFeatures right = FeatureBuilder()
                                  .add(390, 21.0f, pattern(0, rng))   // |dv| = 1: on the row (bound included)
                                  .add(390, 61.5f, pattern(1, rng))   // |dv| = 1.5: another row
                                  .add(400, 100, pattern(2, rng))     // disparity 0
                                  .add(410, 140, pattern(3, rng))     // disparity -10
                                  .add(150, 180, pattern(4, rng))     // disparity 250: largest allowed
                                  .add(149, 220, pattern(5, rng))     // disparity 251
                                  .add(399.5f, 259.2f, pattern(6, rng))  // disparity 0.5, |dv| 0.8
                                  .build();
  EXPECT_EQ(asPairs(stereoMatches(params, left, right)), (Pairs{ { 0, 0 }, { 4, 4 }, { 6, 6 } }));

  params.max_row_difference_px = 2.0;
  params.max_disparity_px = 260.0;
  EXPECT_EQ(asPairs(stereoMatches(params, left, right)), (Pairs{ { 0, 0 }, { 1, 1 }, { 4, 4 }, { 5, 5 }, { 6, 6 } }));
}

TEST(CircleMatcherStereo, RatioTestRejectsAnAmbiguousMatch)
{
  std::mt19937 rng(3);
  // Two left features on the row, equally similar to the right one (axis 7 mixed with axis 40 or
  // 41), and a third far away. Both candidates are admissible: the ratio test must reject.
  // knn = 2 < 3 left features, so the second neighbour is a real second candidate.
  MatcherParams params;
  params.knn = 2;
  const ImageFeatures ambiguous_left = FeatureBuilder()
                                           .add(200, 50, pattern(7, rng, 0.0f, 40, 0.3f))
                                           .add(230, 50, pattern(7, rng, 0.0f, 41, 0.3f))
                                           .add(100, 150, pattern(9, rng))
                                           .build();
  const ImageFeatures right = FeatureBuilder().add(150, 50, pattern(7, rng, 0.0f)).build();
  EXPECT_TRUE(stereoMatches(params, ambiguous_left, right).empty());

  // Control: one candidate clearly better (distance 0 vs 0.6) passes the same test.
  const ImageFeatures clear_left = FeatureBuilder()
                                       .add(200, 50, pattern(7, rng, 0.0f))
                                       .add(230, 50, pattern(7, rng, 0.0f, 41, 0.7f))
                                       .add(100, 150, pattern(9, rng))
                                       .build();
  EXPECT_EQ(asPairs(stereoMatches(params, clear_left, right)), (Pairs{ { 0, 0 } }));

  // ratio = 1 switches the test off: the ambiguous right feature is matched (to either candidate).
  params.ratio = 1.0;
  EXPECT_EQ(stereoMatches(params, ambiguous_left, right).size(), 1u);
}

TEST(CircleMatcherStereo, RatioTestAlsoAppliesWhenTheLeftImageHasAtMostKnnFeatures)
{
  // Same ambiguous case as above with the default knn = 8 > 3 left features: the kd-tree returns
  // every left feature, both candidates are in the list, and the ratio test must still reject.
  std::mt19937 rng(3);
  const ImageFeatures left = FeatureBuilder()
                                 .add(200, 50, pattern(7, rng, 0.0f, 40, 0.3f))
                                 .add(230, 50, pattern(7, rng, 0.0f, 41, 0.3f))
                                 .add(100, 150, pattern(9, rng))
                                 .build();
  const ImageFeatures right = FeatureBuilder().add(150, 50, pattern(7, rng, 0.0f)).build();
  EXPECT_TRUE(stereoMatches(MatcherParams(), left, right).empty())
      << "the ratio test is skipped when knn >= the number of left features";
}

TEST(CircleMatcherStereo, MutualCheckKeepsOneToOne)
{
  std::mt19937 rng(4);
  // Right 0 and right 1 both want left 0 (same pattern, same row); right 0 is the closer
  // descriptor. Right 2 matches left 1 normally.
  const ImageFeatures left = FeatureBuilder().add(300, 50, pattern(0, rng)).add(300, 150, pattern(1, rng)).build();
  const ImageFeatures right = FeatureBuilder()
                                  .add(250, 50, pattern(0, rng, 0.001f))
                                  .add(260, 50, pattern(0, rng, 0.001f, 30, 0.2f))
                                  .add(280, 150, pattern(1, rng))
                                  .build();
  MatcherParams params;
  EXPECT_EQ(asPairs(stereoMatches(params, left, right)), (Pairs{ { 0, 0 }, { 1, 2 } }));

  params.mutual_check = false;
  EXPECT_EQ(asPairs(stereoMatches(params, left, right)), (Pairs{ { 0, 0 }, { 0, 1 }, { 1, 2 } }));
}

/// A random scene of n points with a left and a right feature each (same pattern, small noise),
/// plus unmatched clutter in both images; the right feature of point i is right index perm[i].
struct RandomStereo
{
  ImageFeatures left;
  ImageFeatures right;
  std::vector<int> right_of_left;  ///< -1 for clutter
};

RandomStereo randomStereo(std::uint32_t seed, int points, int clutter)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1200.0f);
  std::uniform_real_distribution<float> v(0.0f, 370.0f);
  std::uniform_real_distribution<float> disparity(1.0f, 100.0f);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  auto random_descriptor = [&]() {
    std::vector<float> d(kDims);
    float norm = 0.0f;
    for (float& x : d)
    {
      x = gauss(rng);
      norm += x * x;
    }
    for (float& x : d)
      x /= std::sqrt(norm);
    return d;
  };
  auto noisy = [&](std::vector<float> d) {
    float norm = 0.0f;
    for (float& x : d)
    {
      x += 0.01f * gauss(rng);
      norm += x * x;
    }
    for (float& x : d)
      x /= std::sqrt(norm);
    return d;
  };
  struct Point
  {
    cv::Point2f pl;
    cv::Point2f pr;
    std::vector<float> d;
  };
  std::vector<Point> scene;
  for (int i = 0; i < points; ++i)
  {
    const cv::Point2f pl(u(rng) + 100.0f, v(rng));
    scene.push_back({ pl, cv::Point2f(pl.x - disparity(rng), pl.y), random_descriptor() });
  }
  std::vector<int> order(points);
  for (int i = 0; i < points; ++i)
    order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);

  FeatureBuilder left;
  FeatureBuilder right;
  RandomStereo out;
  for (int i = 0; i < points; ++i)
    left.add(scene[i].pl.x, scene[i].pl.y, noisy(scene[i].d));
  for (int c = 0; c < clutter; ++c)
    left.add(u(rng), v(rng), random_descriptor());
  out.right_of_left.assign(points + clutter, -1);
  for (int k = 0; k < points; ++k)
  {
    const Point& p = scene[order[k]];
    right.add(p.pr.x, p.pr.y, noisy(p.d));
    out.right_of_left[order[k]] = k;
  }
  for (int c = 0; c < clutter; ++c)
    right.add(u(rng), v(rng), random_descriptor());
  out.left = left.build();
  out.right = right.build();
  return out;
}

TEST(CircleMatcherStereo, RandomSceneHighRecallNoWrongPair)
{
  const RandomStereo s = randomStereo(5, 400, 100);
  // The matching logic, not the approximate search: with the default 12 checks, random 108-D
  // descriptors (far harder for a kd-tree than real ones) lose a few true neighbours.
  MatcherParams params;
  params.kdtree_checks = 64;
  const std::vector<StereoPair> pairs = stereoMatches(params, s.left, s.right);
  int correct = 0;
  std::set<int> lefts;
  std::set<int> rights;
  for (const StereoPair& p : pairs)
  {
    EXPECT_EQ(s.right_of_left[p.left], p.right) << "wrong pair left " << p.left << " right " << p.right;
    correct += s.right_of_left[p.left] == p.right;
    lefts.insert(p.left);
    rights.insert(p.right);
  }
  EXPECT_EQ(lefts.size(), pairs.size());
  EXPECT_EQ(rights.size(), pairs.size());
  // Random 108-D descriptors are far apart: nearly all 400 true pairs must be found, clutter
  // lying on some row by chance may take a few.
  EXPECT_GE(correct, 390);
}

TEST(CircleMatcherStereo, DeterministicAcrossRunsAndMatchers)
{
  // Enough features that the kd-tree search is approximate (checks < leaves): a different tree
  // would give different neighbours.
  const RandomStereo s = randomStereo(6, 1500, 1500);
  MatcherParams params;
  params.kdtree_trees = 4;
  params.kdtree_checks = 8;
  params.ratio = 1.0;
  const Pairs first = asPairs(stereoMatches(params, s.left, s.right));
  // Another matcher after unrelated use of the global RNG, and the same matcher used twice.
  cv::theRNG().next();
  const Pairs second = asPairs(stereoMatches(params, s.left, s.right));
  CircleMatcher reused(params);
  std::vector<StereoPair> pairs;
  reused.indexCurrentLeft(s.left);
  reused.matchStereo(s.right, pairs);
  reused.indexCurrentLeft(s.left);
  reused.matchStereo(s.right, pairs);
  EXPECT_GT(first.size(), 1000u);
  EXPECT_EQ(first, second);
  EXPECT_EQ(first, asPairs(pairs));
}

TEST(CircleMatcherStereo, EmptyInputsGiveNoPairs)
{
  std::mt19937 rng(7);
  const ImageFeatures some = FeatureBuilder().add(100, 50, pattern(0, rng)).build();
  const ImageFeatures none = FeatureBuilder().build();
  EXPECT_TRUE(stereoMatches(MatcherParams(), none, some).empty());
  EXPECT_TRUE(stereoMatches(MatcherParams(), some, none).empty());
}

// ---------------------------------------------------------------------------------------------
// Temporal matching and the circle check
// ---------------------------------------------------------------------------------------------

/**
 * Four scene points A..D (patterns 0..3), 150 px apart, seen in the reference pair and in the
 * current pair after an image motion of (+10, +5) px. The current features are stored in another
 * order than the reference ones, so that indices cannot match by accident.
 */
class CircleScene : public ::testing::Test
{
protected:
  static constexpr int kPoints = 4;
  const float xs_[kPoints] = { 200, 350, 500, 650 };
  const float ys_[kPoints] = { 60, 120, 180, 240 };
  const float disparity_[kPoints] = { 20, 30, 40, 50 };
  const cv::Point2f motion_{ 10.0f, 5.0f };
  // index in the current images of point i
  const int cur_index_[kPoints] = { 2, 0, 3, 1 };

  void SetUp() override
  {
    std::mt19937 rng(11);
    FeatureBuilder left_ref;
    FeatureBuilder right_ref;
    for (int i = 0; i < kPoints; ++i)
    {
      left_ref.add(xs_[i], ys_[i], pattern(i, rng));
      right_ref.add(xs_[i] - disparity_[i], ys_[i], pattern(i, rng));
      stereo_ref_.push_back({ i, i });
      predicted_.push_back(cv::Point2f(xs_[i], ys_[i]) + motion_);
    }
    left_ref_ = left_ref.build();
    right_ref_ = right_ref.build();
    for (int k = 0; k < kPoints; ++k)
    {
      const int i = std::find(cur_index_, cur_index_ + kPoints, k) - cur_index_;
      cur_left_.add(xs_[i] + motion_.x, ys_[i] + motion_.y, pattern(i, rng));
      cur_right_.add(xs_[i] - disparity_[i] + motion_.x, ys_[i] + motion_.y, pattern(i, rng));
      stereo_cur_.push_back({ k, k });
    }
  }

  /// Runs the circle matching with the current features built so far.
  int match(std::vector<QuadMatch>& quads, double window_px = 20.0, MatcherParams params = MatcherParams())
  {
    left_cur_ = cur_left_.build();
    right_cur_ = cur_right_.build();
    CircleMatcher matcher(params);
    matcher.indexCurrentLeft(left_cur_);
    return matcher.matchCircle(left_ref_, right_ref_, stereo_ref_, predicted_, window_px, right_cur_, stereo_cur_,
                               quads);
  }

  /// The quad expected for point i.
  std::vector<int> expectedQuad(int i) const
  {
    return { i, i, cur_index_[i], cur_index_[i] };
  }

  static std::vector<std::vector<int>> asLists(const std::vector<QuadMatch>& quads)
  {
    std::vector<std::vector<int>> out;
    for (const QuadMatch& q : quads)
      out.push_back({ q.left_ref, q.right_ref, q.left_cur, q.right_cur });
    return out;
  }

  ImageFeatures left_ref_;
  ImageFeatures right_ref_;
  std::vector<StereoPair> stereo_ref_;
  std::vector<cv::Point2f> predicted_;
  FeatureBuilder cur_left_;
  FeatureBuilder cur_right_;
  std::vector<StereoPair> stereo_cur_;
  ImageFeatures left_cur_;
  ImageFeatures right_cur_;
};

TEST_F(CircleScene, ConsistentCirclesAllClose)
{
  std::vector<QuadMatch> quads;
  EXPECT_EQ(match(quads), kPoints);
  EXPECT_EQ(asLists(quads), (std::vector<std::vector<int>>{ expectedQuad(0), expectedQuad(1), expectedQuad(2),
                                                           expectedQuad(3) }));
  for (const QuadMatch& q : quads)
  {
    EXPECT_GT(q.distance, 0.0f);
    EXPECT_LT(q.distance, 0.1f);  // same patterns up to 0.002 noise per component
  }
}

TEST_F(CircleScene, StereoPairsFromMatchStereoCloseTheSameCircles)
{
  left_cur_ = cur_left_.build();
  right_cur_ = cur_right_.build();
  CircleMatcher matcher{ MatcherParams() };
  matcher.indexCurrentLeft(left_cur_);
  std::vector<StereoPair> stereo;
  matcher.matchStereo(right_cur_, stereo);
  std::vector<QuadMatch> quads;
  EXPECT_EQ(matcher.matchCircle(left_ref_, right_ref_, stereo_ref_, predicted_, 20.0, right_cur_, stereo, quads),
            kPoints);
  EXPECT_EQ(quads.size(), static_cast<std::size_t>(kPoints));
}

TEST_F(CircleScene, TemporalMatchStaysInsideTheWindow)
{
  // The prediction of point 1 is 30 px off its true position: outside a 20 px window, inside 40 px.
  predicted_[1] += cv::Point2f(30.0f, 0.0f);
  std::vector<QuadMatch> quads;
  EXPECT_EQ(match(quads, 20.0), kPoints - 1);
  EXPECT_EQ(asLists(quads), (std::vector<std::vector<int>>{ expectedQuad(0), expectedQuad(2), expectedQuad(3) }));
  EXPECT_EQ(match(quads, 40.0), kPoints);
  EXPECT_EQ(quads.size(), static_cast<std::size_t>(kPoints));
}

TEST_F(CircleScene, NegativePredictedXSkipsThePair)
{
  predicted_[2] = cv::Point2f(-1.0f, -1.0f);
  std::vector<QuadMatch> quads;
  // A window this large reaches point 2's current feature from (-1, -1) too: only the skip
  // rule can drop it.
  EXPECT_EQ(match(quads, 800.0), kPoints - 1);
  EXPECT_EQ(asLists(quads), (std::vector<std::vector<int>>{ expectedQuad(0), expectedQuad(1), expectedQuad(3) }));
}

TEST_F(CircleScene, TemporalMutualCheckKeepsOneToOne)
{
  // A fifth reference stereo pair with point 0's pattern (slightly less similar) predicted at the
  // same place: both reference pairs want current feature cur_index_[0]; only the closer one keeps it.
  std::mt19937 rng(12);
  FeatureBuilder left_ref;
  FeatureBuilder right_ref;
  for (int i = 0; i < kPoints; ++i)
  {
    left_ref.add(xs_[i], ys_[i], pattern(i, rng));
    right_ref.add(xs_[i] - disparity_[i], ys_[i], pattern(i, rng));
  }
  left_ref.add(xs_[0] + 3, ys_[0], pattern(0, rng, 0.002f, 60, 0.2f));
  right_ref.add(xs_[0] + 3 - disparity_[0], ys_[0], pattern(0, rng, 0.002f, 60, 0.2f));
  left_ref_ = left_ref.build();
  right_ref_ = right_ref.build();
  stereo_ref_.push_back({ 4, 4 });
  predicted_.push_back(predicted_[0]);

  std::vector<QuadMatch> quads;
  EXPECT_EQ(match(quads), kPoints);
  EXPECT_EQ(asLists(quads), (std::vector<std::vector<int>>{ expectedQuad(0), expectedQuad(1), expectedQuad(2),
                                                           expectedQuad(3) }));
  MatcherParams no_mutual;
  no_mutual.mutual_check = false;
  EXPECT_EQ(match(quads, 20.0, no_mutual), kPoints + 1);
}

TEST_F(CircleScene, CircleRejectedWhenTheRightSideDisagrees)
{
  // Point 3's current right feature (the stereo partner of its left match) now looks different
  // (distance about 0.6 to right_ref), while a decoy 8 px below where right_ref is expected has
  // exactly right_ref's pattern. The decoy lies on another row, so it takes no stereo pair, but
  // the circle search finds it clearly more similar: the quad of point 3 must go.
  std::mt19937 rng(13);
  const int i = 3;
  cur_right_ = FeatureBuilder();
  for (int k = 0; k < kPoints; ++k)
  {
    const int p = std::find(cur_index_, cur_index_ + kPoints, k) - cur_index_;
    cur_right_.add(xs_[p] - disparity_[p] + motion_.x, ys_[p] + motion_.y,
                   p == i ? pattern(p, rng, 0.002f, 70, 0.65f) : pattern(p, rng));
  }
  const cv::Point2f expected_right(xs_[i] - disparity_[i] + motion_.x, ys_[i] + motion_.y);
  cur_right_.add(expected_right.x, expected_right.y + 8.0f, pattern(i, rng));

  std::vector<QuadMatch> quads;
  EXPECT_EQ(match(quads), kPoints);  // the temporal match of point 3 is still found
  EXPECT_EQ(asLists(quads), (std::vector<std::vector<int>>{ expectedQuad(0), expectedQuad(1), expectedQuad(2) }));
}

TEST_F(CircleScene, CircleAcceptedWhenTheOtherRightFeatureIsNotClearlyBetter)
{
  // A decoy near the expected right position that is less similar to right_ref than the stereo
  // partner (a consistent circle with clutter around) ...
  std::mt19937 rng(14);
  const int i = 3;
  const cv::Point2f expected_right(xs_[i] - disparity_[i] + motion_.x, ys_[i] + motion_.y);
  cur_right_.add(expected_right.x, expected_right.y + 8.0f, pattern(i, rng, 0.002f, 71, 0.5f));
  std::vector<QuadMatch> quads;
  match(quads);
  EXPECT_EQ(quads.size(), static_cast<std::size_t>(kPoints));

  // ... and one a little more similar than the partner, but within the ratio (0.9): the circle
  // still closes, only a clearly better feature contradicts it. Partner: axis + 0.3 mix, decoy:
  // axis + 0.28 mix, squared distances about 0.084 and 0.074 > 0.81 * 0.084 = 0.068.
  cur_right_ = FeatureBuilder();
  for (int k = 0; k < kPoints; ++k)
  {
    const int p = std::find(cur_index_, cur_index_ + kPoints, k) - cur_index_;
    cur_right_.add(xs_[p] - disparity_[p] + motion_.x, ys_[p] + motion_.y,
                   p == i ? pattern(p, rng, 0.0f, 72, 0.3f) : pattern(p, rng));
  }
  cur_right_.add(expected_right.x, expected_right.y + 8.0f, pattern(i, rng, 0.0f, 73, 0.28f));
  match(quads);
  EXPECT_EQ(quads.size(), static_cast<std::size_t>(kPoints));
}

TEST_F(CircleScene, DecoyOutsideTheWindowDoesNotMatter)
{
  // The same clearly better decoy as in CircleRejectedWhenTheRightSideDisagrees, but 60 px away
  // from where right_ref is expected (window 20 px): the circle closes.
  std::mt19937 rng(15);
  const int i = 3;
  cur_right_ = FeatureBuilder();
  for (int k = 0; k < kPoints; ++k)
  {
    const int p = std::find(cur_index_, cur_index_ + kPoints, k) - cur_index_;
    cur_right_.add(xs_[p] - disparity_[p] + motion_.x, ys_[p] + motion_.y,
                   p == i ? pattern(p, rng, 0.002f, 70, 0.65f) : pattern(p, rng));
  }
  const cv::Point2f expected_right(xs_[i] - disparity_[i] + motion_.x, ys_[i] + motion_.y);
  cur_right_.add(expected_right.x, expected_right.y + 60.0f, pattern(i, rng));
  std::vector<QuadMatch> quads;
  match(quads);
  EXPECT_EQ(quads.size(), static_cast<std::size_t>(kPoints));
}

TEST_F(CircleScene, NoCurrentStereoPartnerNoQuad)
{
  stereo_cur_.erase(stereo_cur_.begin() + cur_index_[1]);
  std::vector<QuadMatch> quads;
  EXPECT_EQ(match(quads), kPoints);  // temporal matches are counted before the circle check
  EXPECT_EQ(asLists(quads), (std::vector<std::vector<int>>{ expectedQuad(0), expectedQuad(2), expectedQuad(3) }));
}

TEST_F(CircleScene, DeterministicOutput)
{
  std::vector<QuadMatch> first;
  std::vector<QuadMatch> second;
  match(first);
  match(second);
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t k = 0; k < first.size(); ++k)
  {
    EXPECT_EQ(asLists({ first[k] }), asLists({ second[k] }));
    EXPECT_EQ(first[k].distance, second[k].distance);
  }
}

TEST(MatcherParams, ValidateNamesTheBadField)
{
  EXPECT_EQ(MatcherParams().validate(), "");
  MatcherParams p;
  p.knn = 1;
  EXPECT_NE(p.validate().find("matcher/knn"), std::string::npos);
  p = MatcherParams();
  p.ratio = 1.5;
  EXPECT_NE(p.validate().find("matcher/ratio"), std::string::npos);
  p = MatcherParams();
  p.initial_window_px = 10.0;
  EXPECT_NE(p.validate().find("matcher/initial_window_px"), std::string::npos);
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
