#ifndef MSD_VO_EVAL_TRAJECTORY_ERROR_H
#define MSD_VO_EVAL_TRAJECTORY_ERROR_H

#include "msd_vo/eval/trajectory.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace msd_vo
{

/// @brief How the estimate is aligned to the ground truth before the absolute trajectory error.
enum class Alignment
{
  None,  ///< compare positions as given
  SE3,   ///< rigid motion, least squares over all positions (Umeyama without scale)
  Sim3   ///< rigid motion and one scale factor (Umeyama with scale)
};

/// @brief Name used in reports and on the command line: "none", "se3" or "sim3".
std::string alignmentName(Alignment alignment);

/**
 * @brief Parses "none", "se3" or "sim3" (case-sensitive).
 * @throws std::runtime_error naming the accepted values otherwise
 */
Alignment parseAlignment(const std::string& name);

/// @brief Summary statistics of a set of errors (as evo reports them; signed for TravelDirectionOffset).
struct ErrorStatistics
{
  std::size_t count = 0;  ///< number of errors
  double rmse = 0.0;      ///< sqrt(mean of squares), NaN when count is 0
  double mean = 0.0;      ///< NaN when count is 0
  double median = 0.0;    ///< middle value, mean of the two middle values for an even count; NaN when empty
  double max = 0.0;       ///< NaN when count is 0
  double min = 0.0;       ///< NaN when count is 0
  double std_dev = 0.0;   ///< population standard deviation, NaN when count is 0
};

/// @brief Computes ErrorStatistics of the given values (same unit as the values).
ErrorStatistics computeStatistics(std::vector<double> values);

/// @brief The standard error of the mean, std_dev / sqrt(count); NaN when count is 0.
double standardError(const ErrorStatistics& stats);

/// @brief Settings of the absolute trajectory error.
struct AteParams
{
  Alignment alignment = Alignment::SE3;  ///< alignment of the estimate to the ground truth
};

/// @brief Result of computeAte().
struct AteResult
{
  Alignment alignment = Alignment::SE3;  ///< alignment used
  /// transform applied to the estimate's positions (est world -> gt world), scale included for Sim3
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  double scale = 1.0;                 ///< scale factor of the alignment [1], 1 unless Sim3
  ErrorStatistics translation;        ///< |p_gt - T p_est| over all frames [m]
  std::vector<double> errors;         ///< per-frame translation error [m]
};

/**
 * @brief Absolute trajectory error: position differences after aligning the estimate.
 * @param ground_truth camera-to-world poses of the ground truth, one per frame
 * @param estimate camera-to-world poses of the estimate, same frames
 * @param params alignment
 * @throws std::runtime_error on a pose count mismatch, fewer than 2 poses, or a Sim3 alignment of
 *         an estimate whose positions are all identical (no scale can be found)
 */
AteResult computeAte(const std::vector<Eigen::Isometry3d>& ground_truth,
                     const std::vector<Eigen::Isometry3d>& estimate, const AteParams& params = AteParams());

/// @brief Unit of the RPE pair distance.
enum class DeltaUnit
{
  Frames,  ///< index distance
  Meters   ///< path length along the trajectory [m]
};

/// @brief Settings of the relative pose error.
struct RpeParams
{
  double delta = 1.0;                  ///< pair distance [frames or m, see unit], > 0; an integer for frames
  DeltaUnit unit = DeltaUnit::Frames;  ///< unit of delta
  /// pick pairs on the ground-truth path instead of the estimate's; evo's default (false) uses the
  /// estimate's path, which matters for DeltaUnit::Meters only
  bool pairs_from_reference = false;
};

/// @brief Result of computeRpe().
struct RpeResult
{
  RpeParams params;                                          ///< settings used
  std::vector<std::pair<std::size_t, std::size_t>> pairs;    ///< frame pairs (i, j), i < j
  ErrorStatistics translation;  ///< translation norm of the relative error pose [m]
  ErrorStatistics rotation;     ///< rotation angle of the relative error pose [deg]
};

/**
 * @brief Frame pairs for the relative pose error, the way evo picks consecutive pairs.
 *
 * Frames: i = 0, delta, 2 delta, ... and pairs of neighbours in that list. Meters: walk along the
 * path accumulating the distance between successive positions; each time the accumulated distance
 * reaches delta, record the index and restart the accumulation there; pairs are neighbours in the
 * recorded list (so frame 0 is not itself recorded, as in evo's filter_pairs_by_path).
 * @param poses camera-to-world poses whose path defines the pairs
 * @param delta pair distance [frames or m], > 0
 * @param unit unit of delta
 * @return pairs (i, j) with i < j; may be empty when the trajectory is too short
 */
std::vector<std::pair<std::size_t, std::size_t>> relativePosePairs(const std::vector<Eigen::Isometry3d>& poses,
                                                                   double delta, DeltaUnit unit);

/**
 * @brief Relative pose error E = inverse(inverse(gt_i) gt_j) (inverse(est_i) est_j) over pairs (i, j).
 *
 * No alignment is needed: only relative motions are compared. When no pair exists (trajectory
 * shorter than delta) the statistics have count 0 and NaN values.
 * @param ground_truth camera-to-world poses of the ground truth, one per frame
 * @param estimate camera-to-world poses of the estimate, same frames
 * @param params pair distance, unit and which path picks the pairs
 * @throws std::runtime_error on a pose count mismatch, fewer than 2 poses or a bad delta
 */
RpeResult computeRpe(const std::vector<Eigen::Isometry3d>& ground_truth,
                     const std::vector<Eigen::Isometry3d>& estimate, const RpeParams& params = RpeParams());

/// @brief Result of computeTravelDirectionOffset(): how far the ground truth's direction of travel
/// is turned against the estimate's, both seen from the camera.
struct TravelDirectionOffset
{
  double pair_distance = 1.0;  ///< ground-truth path between the two frames of a pair [m]
  std::size_t pairs = 0;       ///< frame pairs compared (consecutive pairs pair_distance apart)
  /// azimuth atan2(x, z) of the ground truth's motion in the first camera of the pair minus the
  /// estimate's [deg], wrapped to (-180, 180]; positive: the ground truth heads further right (+x)
  ErrorStatistics lateral;
  /// elevation atan2(y, |(x, z)|) of the ground truth's motion minus the estimate's [deg];
  /// positive: the ground truth heads further down (+y)
  ErrorStatistics vertical;
};

/**
 * @brief The angle between the ground truth's and the estimate's direction of travel, per frame pair.
 *
 * A mean offset that stays the same over the whole drive while its standard error is small is a
 * fixed rotation between the camera and the frame the ground truth gives for it (the GPS/INS to
 * camera calibration, or the camera's principal point): it adds to the KITTI translational error in
 * proportion to the segment length but no rotational error. The pairs are those of the
 * distance-based RPE on the ground-truth path (relativePosePairs(ground_truth, pair_distance,
 * DeltaUnit::Meters)), so short steps, whose direction is mostly noise, are joined first.
 * A pair in which the estimate does not move at all is left out.
 * @param ground_truth camera-to-world poses of the ground truth, one per frame [m]
 * @param estimate camera-to-world poses of the estimate, same frames [m]
 * @param pair_distance ground-truth path between the frames of a pair [m], > 0
 * @return pairs 0 and NaN statistics when the ground truth moves less than 2 pair_distance
 * @throws std::runtime_error on a pose count mismatch, fewer than 2 poses or a bad pair_distance
 */
TravelDirectionOffset computeTravelDirectionOffset(const std::vector<Eigen::Isometry3d>& ground_truth,
                                                   const std::vector<Eigen::Isometry3d>& estimate,
                                                   double pair_distance = 1.0);

/**
 * @brief The estimate with its camera frame turned by a travel direction offset: every pose's
 * orientation is right-multiplied by the inverse of the turn that takes the estimate's mean
 * direction of travel to the ground truth's (offset.lateral about +y, offset.vertical about -x),
 * its positions kept.
 *
 * The KITTI metric of the result tells how much of the translational error the constant offset
 * (the camera-to-ground-truth calibration) makes; it is a diagnosis, not a result, since the turn
 * is measured against the same ground truth.
 * @param estimate camera-to-world poses of the estimate [m]
 * @param offset the offset computeTravelDirectionOffset() measured for it
 * @return the turned estimate
 * @throws std::runtime_error when the offset has no pairs (NaN means)
 */
std::vector<Eigen::Isometry3d> withoutTravelDirectionOffset(const std::vector<Eigen::Isometry3d>& estimate,
                                                            const TravelDirectionOffset& offset);

}  // namespace msd_vo

#endif  // MSD_VO_EVAL_TRAJECTORY_ERROR_H
