#ifndef MSD_VO_EVAL_EVALUATION_REPORT_H
#define MSD_VO_EVAL_EVALUATION_REPORT_H

#include "msd_vo/eval/kitti_metric.h"
#include "msd_vo/eval/trajectory_error.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Settings of a full trajectory evaluation (every metric the package reports).
struct EvaluationParams
{
  KittiMetricParams kitti;              ///< KITTI devkit metric
  AteParams ate;                        ///< absolute trajectory error (alignment)
  double rpe_distance = 10.0;           ///< pair distance of the distance-based RPE [m], > 0
  bool rpe_pairs_from_reference = false;  ///< distance-based RPE pairs on the ground-truth path (evo: estimate)
};

/// @brief Everything evaluateTrajectory() measured; has_estimate is false for a ground-truth-only report.
struct EvaluationReport
{
  std::string title;               ///< free text naming the run, may be empty
  bool has_estimate = false;       ///< false: only frames and path_length are filled
  std::size_t frames = 0;          ///< number of poses
  double path_length = 0.0;        ///< ground-truth path length [m]
  double estimate_path_length = 0.0;  ///< estimated path length [m]
  KittiMetricResult kitti;         ///< KITTI devkit metric
  AteResult ate;                   ///< absolute trajectory error
  RpeResult rpe_per_frame;         ///< RPE over consecutive frames (delta 1 frame)
  RpeResult rpe_distance;          ///< RPE over EvaluationParams::rpe_distance metres
  TravelDirectionOffset travel_direction;  ///< ground truth's direction of travel against the estimate's
  /// the KITTI metric of the estimate turned by travel_direction's mean (withoutTravelDirectionOffset()):
  /// the share of kitti's error the constant offset makes; empty when travel_direction has no pairs
  std::optional<KittiMetricResult> kitti_without_direction_offset;
};

/**
 * @brief Runs every metric on a ground truth and an estimate of the same frames.
 * @param ground_truth camera-to-world poses of the ground truth, one per frame [m]
 * @param estimate camera-to-world poses of the estimate, same frames [m]
 * @param params settings of the metrics
 * @param title free text stored in the report
 * @throws std::runtime_error on a pose count mismatch, fewer than 2 poses or bad settings
 */
EvaluationReport evaluateTrajectory(const std::vector<Eigen::Isometry3d>& ground_truth,
                                    const std::vector<Eigen::Isometry3d>& estimate,
                                    const EvaluationParams& params = EvaluationParams(),
                                    const std::string& title = "");

/**
 * @brief A report on a ground truth alone: frame count and path length.
 * @param ground_truth camera-to-world poses [m]
 * @param title free text stored in the report
 * @throws std::runtime_error for fewer than 2 poses
 */
EvaluationReport describeGroundTruth(const std::vector<Eigen::Isometry3d>& ground_truth,
                                     const std::string& title = "");

/// @brief A human-readable table of the report (several lines, ends with a newline).
std::string formatReportText(const EvaluationReport& report);

/// @brief The report as one JSON object (ends with a newline); NaN values (no segment or pair) become null.
std::string formatReportJson(const EvaluationReport& report);

}  // namespace msd_vo

#endif  // MSD_VO_EVAL_EVALUATION_REPORT_H
