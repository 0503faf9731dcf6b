#include "msd_vo/core/circle_matcher.h"

#include "msd_vo/core/parameter_check.h"

#include <opencv2/core/hal/hal.hpp>
#include <opencv2/flann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace msd_vo
{

namespace
{

/// FLANN's squared L2 with OpenCV's vectorised kernel: cvflann::L2 sums one element after the other
/// (and would stop early at a worst distance the kd-tree never passes). With it the match stage
/// went from 6.9 to 6.5 ms on kitti_raw_0001 (one run each).
struct VectorisedL2 : cvflann::L2<float>
{
  template <typename Iterator1, typename Iterator2>
  ResultType operator()(Iterator1 a, Iterator2 b, size_t size, ResultType /*worst_dist*/ = -1) const
  {
    return cv::hal::normL2Sqr_(&a[0], &b[0], static_cast<int>(size));
  }
};

}  // namespace

// The kd-tree is FLANN's randomised kd-tree as shipped inside OpenCV (opencv2/flann). The
// stand-alone libflann 1.9.2 of Debian 12 shuffles its points with std::random_device while
// building (kdtree_index.h), so two runs over the same frames would build different trees,
// find different approximate neighbours and produce different trajectories. OpenCV's copy
// draws from cv::theRNG(), which we seed before every build: same frames, same matches.
//
// Binary descriptors (ORB, CV_8U) skip the tree: see bestMatchBinary().
//
// The tree indexes a key per corner rather than the raw 108 floats: the MSD summed over its
// scales (36 floats: per sub-region and gradient component) and the image row times row_weight
// (the other float descriptors have one scale: their key is the whole descriptor and the row).
// A best-bin-first search with a few dozen checks finds the neighbours of a 37-D key far more
// reliably than of a 108-D vector, building the tree costs a third, and the row makes the
// search look at candidates that can pass the stereo row constraint or the temporal window
// first. The candidates are then ranked by the full descriptor distance (plus the same row
// term), so the ratio test and the match choice see the whole descriptor.
struct CircleMatcher::Index
{
  Index(const cv::Mat& keys, int trees, int checks)
    : data(reinterpret_cast<float*>(keys.data), keys.rows, keys.cols)
    , tree(data, cvflann::KDTreeIndexParams(trees))
    , search(checks)
  {
  }

  cvflann::Matrix<float> data;
  cvflann::KDTreeIndex<VectorisedL2> tree;
  const cvflann::SearchParams search;  // built once: it is a map of named values
};

std::string MatcherParams::validate() const
{
  ParameterCheck check;
  check.inRange("matcher/kdtree_trees", kdtree_trees, 1, 16)
      .inRange("matcher/kdtree_checks", kdtree_checks, 1, 100000)
      .rule(knn >= 2 && knn <= 100, "matcher/knn", knn, "must be in [2, 100] (the ratio test needs 2)")
      .rule(ratio > 0.0 && ratio <= 1.0, "matcher/ratio", ratio, "must be in (0, 1]; 1 switches the ratio test off")
      .inRange("matcher/max_row_difference_px", max_row_difference_px, 0.0, 100.0)
      .inRangeAbove("matcher/max_disparity_px", max_disparity_px, 0.0, 100000.0)
      .inRange("matcher/row_weight", row_weight, 0.0, 1000.0)
      .inRangeAbove("matcher/temporal_window_px", temporal_window_px, 0.0, 100000.0)
      .rule(initial_window_px >= temporal_window_px && initial_window_px <= 100000.0, "matcher/initial_window_px",
            initial_window_px,
            "must be in [matcher/temporal_window_px = " + ParameterCheck::text(temporal_window_px) + ", 100000]");
  return check.message();
}

CircleMatcher::CircleMatcher(const MatcherParams& params, int descriptor_scales)
  : params_(params), scales_(std::max(1, descriptor_scales))
{
  knn_indices_.resize(params_.knn);
  knn_distances_.resize(params_.knn);
  ranked_.resize(params_.knn);
}

void CircleMatcher::makeKey(const float* descriptor, float row, float* key) const
{
  const int block = key_dims_ - 1;
  for (int j = 0; j < block; ++j)
  {
    float sum = 0.0f;
    for (int s = 0; s < scales_; ++s)
      sum += descriptor[s * block + j];
    key[j] = sum;
  }
  key[block] = static_cast<float>(params_.row_weight) * row;
}

CircleMatcher::~CircleMatcher() = default;

void CircleMatcher::indexCurrentLeft(const ImageFeatures& left)
{
  left_cur_ = &left;
  index_.reset();
  if (left.descriptors.empty())
  {
    return;
  }
  binary_ = left.descriptors.type() == CV_8U;
  if (binary_)
  {
    // Binary descriptors: no kd-tree (it needs L2), an exact search per query among the features
    // the geometry admits (see bestMatchBinary()).
    left_by_row_.resize(left.size());
    for (int i = 0; i < static_cast<int>(left.size()); ++i)
      left_by_row_[i] = { left.keypoints[i].pt.y, i };
    std::sort(left_by_row_.begin(), left_by_row_.end());
    return;
  }
  CV_Assert(left.descriptors.type() == CV_32F && left.descriptors.isContinuous() &&
            left.descriptors.cols % scales_ == 0);
  key_dims_ = left.descriptors.cols / scales_ + 1;
  keys_.create(left.descriptors.rows, key_dims_, CV_32F);
  for (int i = 0; i < left.descriptors.rows; ++i)
    makeKey(left.descriptors.ptr<float>(i), left.keypoints[i].pt.y, keys_.ptr<float>(i));
  query_key_.resize(key_dims_);
  const cv::RNG saved = cv::theRNG();
  cv::theRNG() = cv::RNG(params_.seed);
  index_ = std::make_unique<Index>(keys_, params_.kdtree_trees, params_.kdtree_checks);
  index_->tree.buildIndex();
  cv::theRNG() = saved;
}

template <typename Admissible>
bool CircleMatcher::bestMatch(const float* query, float row, Admissible admissible, Candidate& best)
{
  const int k = std::min<int>(params_.knn, static_cast<int>(left_cur_->size()));
  if (!index_ || k < 1)
  {
    return false;
  }
  makeKey(query, row, query_key_.data());
  cvflann::KNNResultSet<float> result(k);
  result.init(knn_indices_.data(), knn_distances_.data());
  index_->tree.findNeighbors(result, query_key_.data(), index_->search);
  // Rank the key's neighbours by the full descriptor distance (and the same row term).
  const int dims = left_cur_->descriptors.cols;
  const float weight = static_cast<float>(params_.row_weight);
  for (int i = 0; i < k; ++i)
  {
    const int train = knn_indices_[i];
    const float dy = weight * (left_cur_->keypoints[train].pt.y - row);
    ranked_[i] = { cv::hal::normL2Sqr_(query, left_cur_->descriptors.ptr<float>(train), dims) + dy * dy, train };
  }
  std::sort(ranked_.begin(), ranked_.begin() + k);
  for (int i = 0; i < k; ++i)
  {
    knn_distances_[i] = ranked_[i].first;
    knn_indices_[i] = ranked_[i].second;
  }

  // Neighbours come sorted by distance. The ratio test compares the best admissible candidate
  // with the second admissible one; when only one is in the list, the farthest neighbour
  // returned bounds every candidate not returned from below. Without a second candidate and
  // without such a bound (the best is the last returned, or every feature was returned) there
  // is nothing to compare with.
  int first = -1;
  bool second_found = false;
  float second_distance = knn_distances_[k - 1];
  for (int i = 0; i < k; ++i)
  {
    if (!admissible(knn_indices_[i]))
      continue;
    if (first < 0)
    {
      first = i;
    }
    else
    {
      second_distance = knn_distances_[i];
      second_found = true;
      break;
    }
  }
  if (first < 0)
  {
    return false;
  }
  const float ratio_sq = static_cast<float>(params_.ratio * params_.ratio);
  const bool only_candidate =
      !second_found && ((first == k - 1) || (k == static_cast<int>(left_cur_->size())));
  if (params_.ratio < 1.0 && !only_candidate && !(knn_distances_[first] < ratio_sq * second_distance))
  {
    return false;
  }
  best.train = knn_indices_[first];
  best.squared_distance = knn_distances_[first];
  return true;
}

// Brute force rather than FLANN's LSH index: the stereo rows (+-1 px) and the temporal window
// leave a few to a few hundred candidates per query, each one 32-byte Hamming distance (a few
// popcounts), so the exact search is cheap, and unlike LSH it never misses the true nearest
// neighbour nor needs tuning (table count, key size, probes). Measured on kitti_raw_0001 (about
// 1000 corners per image, single-threaded, median of 54 frames, doc/descriptor_study): the whole
// matching stage takes 1.4 ms with ORB against 5.6 ms for MSD through the kd-tree.
template <typename Admissible>
bool CircleMatcher::bestMatchBinary(const uchar* query, float row_min, float row_max, Admissible admissible,
                                    Candidate& best)
{
  const int bytes = left_cur_->descriptors.cols;
  auto it = std::lower_bound(left_by_row_.begin(), left_by_row_.end(), std::make_pair(row_min, -1));
  int first = -1;
  int best_distance = std::numeric_limits<int>::max();
  int second_distance = std::numeric_limits<int>::max();
  for (; it != left_by_row_.end() && it->first <= row_max; ++it)
  {
    const int train = it->second;
    if (!admissible(train))
      continue;
    const int distance = cv::hal::normHamming(query, left_cur_->descriptors.ptr<uchar>(train), bytes);
    if (distance < best_distance)
    {
      second_distance = best_distance;
      best_distance = distance;
      first = train;
    }
    else if (distance < second_distance)
    {
      second_distance = distance;
    }
  }
  if (first < 0)
  {
    return false;
  }
  // The search is exact: a single admissible candidate has no competitor and is accepted.
  const float best_sq = static_cast<float>(best_distance) * static_cast<float>(best_distance);
  const float ratio_sq = static_cast<float>(params_.ratio * params_.ratio);
  if (params_.ratio < 1.0 && second_distance != std::numeric_limits<int>::max() &&
      !(best_sq < ratio_sq * static_cast<float>(second_distance) * static_cast<float>(second_distance)))
  {
    return false;
  }
  best.train = first;
  best.squared_distance = best_sq;
  return true;
}

float CircleMatcher::squaredDistance(const cv::Mat& da, int a, const cv::Mat& db, int b) const
{
  if (binary_)
  {
    const float d = static_cast<float>(cv::hal::normHamming(da.ptr<uchar>(a), db.ptr<uchar>(b), da.cols));
    return d * d;
  }
  return cv::hal::normL2Sqr_(da.ptr<float>(a), db.ptr<float>(b), da.cols);
}

void CircleMatcher::indexRight(const ImageFeatures& right, double cell_px)
{
  grid_cell_ = std::max(1.0f, static_cast<float>(cell_px));
  float max_x = 0.0f;
  float max_y = 0.0f;
  for (const cv::KeyPoint& k : right.keypoints)
  {
    max_x = std::max(max_x, k.pt.x);
    max_y = std::max(max_y, k.pt.y);
  }
  grid_cols_ = static_cast<int>(max_x / grid_cell_) + 1;
  grid_rows_ = static_cast<int>(max_y / grid_cell_) + 1;
  // Counting sort of the features by cell: cell c holds grid_order_[grid_start_[c] .. grid_start_[c + 1]).
  grid_start_.assign(grid_cols_ * grid_rows_ + 1, 0);
  for (const cv::KeyPoint& k : right.keypoints)
    ++grid_start_[cellOf(k.pt) + 1];
  for (std::size_t c = 1; c < grid_start_.size(); ++c)
    grid_start_[c] += grid_start_[c - 1];
  grid_order_.resize(right.size());
  std::vector<int>& next = grid_cursor_;
  next.assign(grid_start_.begin(), grid_start_.end() - 1);
  for (int i = 0; i < static_cast<int>(right.size()); ++i)
    grid_order_[next[cellOf(right.keypoints[i].pt)]++] = i;
}

int CircleMatcher::cellOf(const cv::Point2f& p) const
{
  const int col = std::min(grid_cols_ - 1, std::max(0, static_cast<int>(p.x / grid_cell_)));
  const int row = std::min(grid_rows_ - 1, std::max(0, static_cast<int>(p.y / grid_cell_)));
  return row * grid_cols_ + col;
}

int CircleMatcher::nearestRight(const cv::Mat& query_descriptors, int query_row, const cv::Point2f& centre,
                                double radius_px, const ImageFeatures& right, float* squared_distance) const
{
  const double radius_sq = radius_px * radius_px;
  const int col0 = std::max(0, static_cast<int>((centre.x - radius_px) / grid_cell_));
  const int col1 = std::min(grid_cols_ - 1, static_cast<int>((centre.x + radius_px) / grid_cell_));
  const int row0 = std::max(0, static_cast<int>((centre.y - radius_px) / grid_cell_));
  const int row1 = std::min(grid_rows_ - 1, static_cast<int>((centre.y + radius_px) / grid_cell_));
  int best = -1;
  float best_distance = std::numeric_limits<float>::max();
  for (int row = row0; row <= row1; ++row)
  {
    for (int col = col0; col <= col1; ++col)
    {
      const int cell = row * grid_cols_ + col;
      for (int k = grid_start_[cell]; k < grid_start_[cell + 1]; ++k)
      {
        const int index = grid_order_[k];
        const cv::Point2f d = right.keypoints[index].pt - centre;
        if (d.x * d.x + d.y * d.y > radius_sq)
          continue;
        const float distance = squaredDistance(query_descriptors, query_row, right.descriptors, index);
        if (distance < best_distance)
        {
          best_distance = distance;
          best = index;
        }
      }
    }
  }
  *squared_distance = best_distance;
  return best;
}

void CircleMatcher::matchStereo(const ImageFeatures& right, std::vector<StereoPair>& pairs)
{
  pairs.clear();
  const std::size_t n_left = left_cur_ ? left_cur_->size() : 0;
  if (n_left == 0 || right.size() == 0)
  {
    return;
  }
  claimed_by_.assign(n_left, -1);
  claimed_distance_.assign(n_left, 0.0f);
  const auto& left_kp = left_cur_->keypoints;
  for (int r = 0; r < static_cast<int>(right.size()); ++r)
  {
    const cv::Point2f& pr = right.keypoints[r].pt;
    auto on_row = [&](int l) {
      const cv::Point2f& pl = left_kp[l].pt;
      const double disparity = pl.x - pr.x;
      return std::abs(pl.y - pr.y) <= params_.max_row_difference_px && disparity > 0.0 &&
             disparity <= params_.max_disparity_px;
    };
    Candidate best;
    const float row_tolerance = static_cast<float>(params_.max_row_difference_px);
    const bool found = binary_ ? bestMatchBinary(right.descriptors.ptr<uchar>(r), pr.y - row_tolerance,
                                                 pr.y + row_tolerance, on_row, best)
                               : bestMatch(right.descriptors.ptr<float>(r), pr.y, on_row, best);
    if (!found)
      continue;
    if (!params_.mutual_check)
    {
      pairs.push_back({ best.train, r });
    }
    else if (claimed_by_[best.train] < 0 || best.squared_distance < claimed_distance_[best.train])
    {
      claimed_by_[best.train] = r;
      claimed_distance_[best.train] = best.squared_distance;
    }
  }
  if (params_.mutual_check)
  {
    for (int l = 0; l < static_cast<int>(n_left); ++l)
    {
      if (claimed_by_[l] >= 0)
        pairs.push_back({ l, claimed_by_[l] });
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const StereoPair& a, const StereoPair& b) {
    return a.left != b.left ? a.left < b.left : a.right < b.right;
  });
}

int CircleMatcher::matchCircle(const ImageFeatures& left_ref, const ImageFeatures& right_ref,
                               const std::vector<StereoPair>& stereo_ref,
                               const std::vector<cv::Point2f>& predicted_left, double window_px,
                               const ImageFeatures& right_cur, const std::vector<StereoPair>& stereo_cur, std::vector<QuadMatch>& quads)
{
  quads.clear();
  const std::size_t n_left = left_cur_ ? left_cur_->size() : 0;
  if (n_left == 0 || stereo_ref.empty() || stereo_cur.empty())
  {
    return 0;
  }
  CV_Assert(predicted_left.size() == stereo_ref.size());

  indexRight(right_cur, params_.temporal_window_px);
  right_of_left_.assign(n_left, -1);
  for (const StereoPair& pair : stereo_cur)
  {
    right_of_left_[pair.left] = pair.right;
  }

  // Temporal: left_ref -> left_t, near the predicted position, one-to-one.
  claimed_by_.assign(n_left, -1);
  claimed_distance_.assign(n_left, 0.0f);
  const auto& left_kp = left_cur_->keypoints;
  const double window_sq = window_px * window_px;
  std::vector<int> temporal(stereo_ref.size(), -1);
  std::vector<float> temporal_distance(stereo_ref.size(), 0.0f);
  for (int i = 0; i < static_cast<int>(stereo_ref.size()); ++i)
  {
    const cv::Point2f expected = predicted_left[i];
    if (expected.x < 0.0f)
      continue;
    auto in_window = [&](int l) {
      const cv::Point2f d = left_kp[l].pt - expected;
      return d.x * d.x + d.y * d.y <= window_sq;
    };
    Candidate best;
    const float window = static_cast<float>(window_px);
    const bool found = binary_ ? bestMatchBinary(left_ref.descriptors.ptr<uchar>(stereo_ref[i].left),
                                                 expected.y - window, expected.y + window, in_window, best)
                               : bestMatch(left_ref.descriptors.ptr<float>(stereo_ref[i].left), expected.y,
                                           in_window, best);
    if (!found)
      continue;
    temporal[i] = best.train;
    temporal_distance[i] = best.squared_distance;
    if (claimed_by_[best.train] < 0 || best.squared_distance < claimed_distance_[best.train])
    {
      claimed_by_[best.train] = i;
      claimed_distance_[best.train] = best.squared_distance;
    }
  }
  const float ratio_sq = static_cast<float>(params_.ratio * params_.ratio);
  int temporal_matches = 0;
  for (int i = 0; i < static_cast<int>(stereo_ref.size()); ++i)
  {
    const int l = temporal[i];
    if (l < 0)
      continue;
    if (params_.mutual_check && claimed_by_[l] != i)
      continue;
    ++temporal_matches;
    const int r_cur = right_of_left_[l];
    if (r_cur < 0)
      continue;
    // Close the circle through the right images: among the current right features around the
    // stereo partner of the left match, that partner must be (about) the nearest to the reference
    // right feature's descriptor. An exact local search: the kd-tree holds the left image only.
    float nearest_distance = 0.0f;
    const int nearest = nearestRight(right_ref.descriptors, stereo_ref[i].right, right_cur.keypoints[r_cur].pt,
                                     params_.temporal_window_px, right_cur, &nearest_distance);
    const float right_distance =
        squaredDistance(right_ref.descriptors, stereo_ref[i].right, right_cur.descriptors, r_cur);
    // It closes when r_cur is the nearest, or no farther than the ratio test would tolerate: only a
    // clearly more similar right feature contradicts the circle.
    if (nearest < 0 || (nearest != r_cur && !(ratio_sq * right_distance <= nearest_distance)))
      continue;
    quads.push_back({ stereo_ref[i].left, stereo_ref[i].right, l, r_cur,
                      std::sqrt(temporal_distance[i]) + std::sqrt(right_distance) });
  }
  return temporal_matches;
}

}  // namespace msd_vo
