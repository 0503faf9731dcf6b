#ifndef MSD_VO_EVAL_KITTI_METRIC_H
#define MSD_VO_EVAL_KITTI_METRIC_H

#include "msd_vo/eval/trajectory.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Settings of the KITTI odometry devkit metric.
 *
 * The defaults are the devkit's: segments of 100, 200, ..., 800 m starting at every 10th frame.
 */
struct KittiMetricParams
{
  /// segment lengths [m], used when the ground-truth path is at least as long as the shortest one
  std::vector<double> segment_lengths = { 100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0 };
  /// segment lengths as fractions of the whole path [1], used for paths shorter than every
  /// entry of segment_lengths (short sequences)
  std::vector<double> short_sequence_fractions = { 0.2, 0.4, 0.6, 0.8 };
  std::size_t step = 10;  ///< distance between the first frames of two segments [frames], > 0
};

/// @brief Which set of segment lengths the metric used.
enum class SegmentRule
{
  Absolute,      ///< KittiMetricParams::segment_lengths [m]
  ShortSequence  ///< KittiMetricParams::short_sequence_fractions of the path length
};

/// @brief The error of one segment (first frame, length).
struct SegmentError
{
  std::size_t first_frame = 0;   ///< index of the segment's first pose
  std::size_t last_frame = 0;    ///< index of the first pose at least `length` further along the path
  double length = 0.0;           ///< nominal segment length [m], the divisor of both errors (Absolute rule)
  double path_length = 0.0;      ///< ground-truth path from first to last frame [m], >= length; the divisor
                                 ///< of both errors under the ShortSequence rule
  double translation_error = 0.0;  ///< |t| of the error pose per metre [m/m]
  double rotation_error = 0.0;     ///< angle of the error pose per metre [rad/m]
};

/// @brief Averages over the segments of one length.
struct SegmentLengthSummary
{
  double length = 0.0;                    ///< segment length [m]
  std::size_t segment_count = 0;          ///< segments of this length found
  double translation_error_percent = 0.0; ///< mean translational error [%], NaN if no segment
  double rotation_error_deg_per_m = 0.0;  ///< mean rotational error [deg/m], NaN if no segment
  /// mean ground-truth path actually covered by these segments [m], NaN if no segment; it exceeds
  /// length by up to one frame's travel and the errors are divided by length, so e.g. a 1 % scale
  /// error reads as about 1 % x mean_path_length / length
  double mean_path_length = 0.0;
};

/// @brief Result of computeKittiMetric().
struct KittiMetricResult
{
  SegmentRule rule = SegmentRule::Absolute;  ///< which segment lengths were used
  std::string rule_description;  ///< one line naming the lengths and the step, for reports
  double path_length = 0.0;      ///< ground-truth path length [m]
  std::size_t segment_count = 0; ///< segments over all lengths
  /// mean translational error over all segments of all lengths [%], NaN if no segment exists
  double translation_error_percent = 0.0;
  /// mean rotational error over all segments of all lengths [deg/m], NaN if no segment exists
  double rotation_error_deg_per_m = 0.0;
  /// the same means with every segment's error divided by its nominal length, as the devkit does
  /// (equal to the two above under SegmentRule::Absolute; on a short sequence 3-5 % higher, since
  /// a segment covers up to one frame's travel more than its nominal length)
  double translation_error_percent_nominal = 0.0;
  double rotation_error_deg_per_m_nominal = 0.0;  ///< [deg/m], see translation_error_percent_nominal
  std::vector<SegmentLengthSummary> per_length;  ///< one entry per segment length, in order
  std::vector<SegmentError> segments;            ///< every segment evaluated
};

/**
 * @brief The KITTI odometry devkit metric (translational and rotational drift over path segments).
 *
 * For every first frame f = 0, step, 2 step, ... and every segment length L, the last frame l is
 * the first index with dist[l] >= dist[f] + L (the segment is skipped when there is none; the
 * devkit's code tests >, which differs only when a distance equals the target exactly). The
 * error pose is inverse(inverse(gt[f]) gt[l]) (inverse(est[f]) est[l]); its translation norm and
 * rotation angle, divided by L, are the segment's errors. Results are means over all segments.
 * When the ground-truth path is shorter than every entry of params.segment_lengths, the lengths
 * are params.short_sequence_fractions times the path length instead (SegmentRule::ShortSequence).
 * A ground truth standing still (path length 0) has no segments: the means are NaN.
 *
 * @param ground_truth camera-to-world poses of the ground truth, one per frame
 * @param estimate camera-to-world poses of the estimate, same frames (any world frame: only
 *        relative poses are compared)
 * @param params segment lengths and step
 * @throws std::runtime_error when the pose counts differ, fewer than 2 poses are given or the
 *         parameters are unusable (empty lengths, step 0, non-positive length)
 */
KittiMetricResult computeKittiMetric(const std::vector<Eigen::Isometry3d>& ground_truth,
                                     const std::vector<Eigen::Isometry3d>& estimate,
                                     const KittiMetricParams& params = KittiMetricParams());

}  // namespace msd_vo

#endif  // MSD_VO_EVAL_KITTI_METRIC_H
