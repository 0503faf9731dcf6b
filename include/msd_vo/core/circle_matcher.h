#ifndef MSD_VO_CORE_CIRCLE_MATCHER_H
#define MSD_VO_CORE_CIRCLE_MATCHER_H

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <memory>
#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Corners and descriptors of one image.
struct ImageFeatures
{
  std::vector<cv::KeyPoint> keypoints;  ///< integer corner positions [px]
  /// One row per keypoint: CV_32F (float descriptors, L2 distance; e.g. L2-normalised MSD) or
  /// CV_8U (binary descriptors such as ORB, Hamming distance).
  cv::Mat descriptors;

  std::size_t size() const
  {
    return keypoints.size();
  }
};

/// @brief Parameters of the kd-tree matching (stereo, temporal and the circle check).
struct MatcherParams
{
  int kdtree_trees = 1;                 ///< randomised kd-trees in the FLANN index
  int kdtree_checks = 12;               ///< leaves visited per query: recall vs speed
  int knn = 8;                          ///< neighbours fetched per query before the geometric constraints
  /// Weight of the image row in the kd-tree key [1/px] (see circle_matcher.cpp): 0.02 makes a row
  /// 10 px away cost as much as a descriptor distance of 0.2 (unit-length descriptors).
  double row_weight = 0.02;
  double ratio = 0.9;                   ///< accept when best < ratio * second best descriptor distance (1 = off)
  bool mutual_check = true;             ///< keep one-to-one matches: a train feature goes to its best query only
  double max_row_difference_px = 1.0;   ///< stereo: |v_left - v_right| tolerance [px]
  double max_disparity_px = 250.0;      ///< stereo: largest disparity u_left - u_right [px]; smallest is > 0
  double temporal_window_px = 40.0;     ///< temporal: largest distance of a match from its predicted position [px]
  double initial_window_px = 200.0;     ///< temporal window when no motion prediction exists (start, after a failure) [px]
  unsigned int seed = 42;               ///< seed of the kd-tree construction (FLANN randomises the split dimensions)

  /// @return empty when consistent, otherwise what to change.
  std::string validate() const;
};

/// @brief A stereo correspondence of one frame: keypoint indices into the left and right image.
struct StereoPair
{
  int left;
  int right;
};

/// @brief A circular match over two stereo frames: reference (r) and current (c) frame indices.
struct QuadMatch
{
  int left_ref;
  int right_ref;
  int left_cur;
  int right_cur;
  float distance;  ///< sum of the four descriptor distances around the circle (lower = more similar)
};

/**
 * @brief Matches features with one FLANN kd-tree per frame, built on the current left descriptors.
 *
 * Float descriptors (CV_32F) go through the kd-tree and the L2 distance. Binary descriptors
 * (CV_8U) are matched by Hamming distance with an exact search among the candidates the geometric
 * constraint admits (the same stereo rows or temporal window), found through the features sorted
 * by image row; everything after the search (ratio test, mutual check, circle) is the same, with
 * the squared Hamming distance in place of the squared L2 distance. The type is taken from the
 * descriptors given to indexCurrentLeft(); all features of a frame pair must have the same type.
 *
 * Call indexCurrentLeft() once per frame, then matchStereo() (right_t -> left_t) and, when a
 * reference frame exists, matchCircle() (left_ref -> left_t). Both queries go to the same tree. A
 * quad survives only if the circle left_ref <-> right_ref (kept from the reference frame) <->
 * right_t <-> left_t closes: left_ref's temporal match in left_t has a stereo partner right_t, and
 * no current right feature within temporal_window_px of right_t is clearly (by the ratio) more
 * similar to right_ref than right_t is (an exact local search).
 */
class CircleMatcher
{
public:
  /**
   * @param params matching parameters
   * @param descriptor_scales scales of the descriptors (MSD: patch sizes): the kd-tree key sums
   *        the descriptor over them; 1 indexes the whole descriptor (every other descriptor; not
   *        used for binary descriptors)
   */
  explicit CircleMatcher(const MatcherParams& params, int descriptor_scales = 1);
  ~CircleMatcher();
  CircleMatcher(const CircleMatcher&) = delete;
  CircleMatcher& operator=(const CircleMatcher&) = delete;

  /**
   * @brief Builds the kd-tree on the current left descriptors (kept by reference: @p left must
   *        outlive the matching calls of this frame).
   */
  void indexCurrentLeft(const ImageFeatures& left);

  /**
   * @brief Stereo matches of the current frame: each right feature is looked up in the left tree;
   *        candidates must lie on the same rectified row and have disparity in (0, max].
   * @param right current right features
   * @param pairs output, sorted by left index
   */
  void matchStereo(const ImageFeatures& right, std::vector<StereoPair>& pairs);

  /**
   * @brief Temporal matching and the circle check.
   * @param left_ref, right_ref features of the reference frame
   * @param stereo_ref stereo pairs of the reference frame
   * @param predicted_left where each stereo_ref pair is expected in the current left image [px]
   *        (same order as stereo_ref), e.g. from the previous motion, or the reference position
   *        itself when no prediction exists; a negative x skips the pair (predicted off-image)
   * @param window_px search radius around the prediction [px]
   * @param right_cur current right features
   * @param stereo_cur stereo pairs of the current frame (from matchStereo())
   * @param quads output, closed circles
   * @return number of temporal matches (left_ref -> left_t) before the circle check
   */
  int matchCircle(const ImageFeatures& left_ref, const ImageFeatures& right_ref,
                  const std::vector<StereoPair>& stereo_ref, const std::vector<cv::Point2f>& predicted_left,
                  double window_px, const ImageFeatures& right_cur, const std::vector<StereoPair>& stereo_cur,
                  std::vector<QuadMatch>& quads);

private:
  struct Index;
  struct Candidate
  {
    int train;
    float squared_distance;
  };

  /// Sorts the right features into a grid of @p cell_px cells for nearestRight().
  void indexRight(const ImageFeatures& right, double cell_px);
  int cellOf(const cv::Point2f& p) const;
  /// Index of the right feature within @p radius_px of @p centre nearest to descriptor row
  /// @p query_row of @p query_descriptors (-1: none).
  int nearestRight(const cv::Mat& query_descriptors, int query_row, const cv::Point2f& centre, double radius_px,
                   const ImageFeatures& right, float* squared_distance) const;
  /// The kd-tree key of a descriptor seen on image row @p row (key_dims_ floats).
  void makeKey(const float* descriptor, float row, float* key) const;
  /// Best neighbour of @p query (a descriptor, expected on image row @p row) among those
  /// @p admissible accepts, after the ratio test.
  template <typename Admissible>
  bool bestMatch(const float* query, float row, Admissible admissible, Candidate& best);
  /// The same for binary descriptors: exact search among the current left features on image rows
  /// [row_min, row_max] that @p admissible accepts.
  template <typename Admissible>
  bool bestMatchBinary(const uchar* query, float row_min, float row_max, Admissible admissible, Candidate& best);
  /// Squared descriptor distance (L2 or Hamming) between row @p a of @p da and row @p b of @p db.
  float squaredDistance(const cv::Mat& da, int a, const cv::Mat& db, int b) const;

  MatcherParams params_;
  int scales_ = 1;
  bool binary_ = false;                           // the current frame's descriptors are CV_8U
  std::vector<std::pair<float, int>> left_by_row_;  // binary: (row, index) of the current left features, sorted
  int key_dims_ = 0;
  cv::Mat keys_;                                  // one key per current left feature
  std::vector<float> query_key_;
  std::vector<std::pair<float, int>> ranked_;     // (full distance, train index) of the neighbours
  std::unique_ptr<Index> index_;
  const ImageFeatures* left_cur_ = nullptr;
  std::vector<int> knn_indices_;
  std::vector<float> knn_distances_;
  std::vector<int> claimed_by_;   // per left_t feature: which query holds it (mutual check)
  std::vector<float> claimed_distance_;
  std::vector<int> right_of_left_;
  float grid_cell_ = 1.0f;
  int grid_cols_ = 0;
  int grid_rows_ = 0;
  std::vector<int> grid_start_;
  std::vector<int> grid_cursor_;
  std::vector<int> grid_order_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_CIRCLE_MATCHER_H
