#ifndef MSD_VO_CORE_FRAME_RESULT_H
#define MSD_VO_CORE_FRAME_RESULT_H

#include "msd_vo/core/gyro_prediction.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Outcome of one stereo frame.
enum class TrackingStatus
{
  Ok,                ///< motion estimated
  FirstFrame,        ///< odometry (re)started on this frame: pose as set, no motion yet
  InvalidInput,      ///< images or stamp rejected; the odometry state is unchanged
  TooFewCorners,     ///< detection found too few corners
  TooFewMatches,     ///< too few circular matches to estimate a motion
  RansacFailed,      ///< no motion hypothesis explained enough matches
  NotConverged,      ///< the final Gauss-Newton did not converge
};

/// @brief Lower-case name of a status, e.g. "too_few_matches" (used in logs, CSV and ROS messages).
const char* toString(TrackingStatus status);

/// @brief Counts per pipeline step.
struct StageCounts
{
  int corners_left = 0;        ///< FAST corners kept in the left image
  int corners_right = 0;       ///< FAST corners kept in the right image
  int stereo_matches = 0;      ///< right_t -> left_t matches on the same row
  int temporal_matches = 0;    ///< left_ref -> left_t matches
  int circular_matches = 0;    ///< quads whose circle closed
  int bucketed_matches = 0;    ///< quads left after bucketing
  int inliers = 0;             ///< RANSAC inliers of the final motion
};

/// @brief Wall time per pipeline step [ms].
struct StageTimes
{
  double detect_ms = 0.0;    ///< FAST + grid, both images
  double describe_ms = 0.0;  ///< integral images + MSD, both images
  double match_ms = 0.0;     ///< kd-tree build, stereo, temporal, circle, bucketing, refinement
  double estimate_ms = 0.0;  ///< triangulation, RANSAC, Gauss-Newton, covariance
  double total_ms = 0.0;     ///< the whole frame
};

/// @brief A 6x6 covariance; order (x, y, z, rot_x, rot_y, rot_z) as in ROS messages.
using Covariance6d = Eigen::Matrix<double, 6, 6>;

/**
 * @brief Everything the pipeline knows about one stereo frame.
 *
 * Frames: "camera" is the left camera's optical frame (x right, y down, z forward). The world
 * frame is the left camera of the first frame (or the pose given to setPose()).
 * Covariances are of a right perturbation: true = estimate * Exp(e), e = (translation, rotation)
 * expressed in the current camera frame, i.e. the convention of a ROS twist in the child frame.
 */
struct FrameResult
{
  TrackingStatus status = TrackingStatus::InvalidInput;
  std::string reason;              ///< why the status is not Ok (empty when Ok)
  double stamp = 0.0;              ///< stamp given with the images [s]

  /// Motion since the previous processed frame: pose of the current camera in the previous one.
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  /// Covariance of motion; large and finite when the status is not Ok.
  Covariance6d motion_covariance = Covariance6d::Identity();
  /// Pose of the current camera in the world frame.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  /// Covariance of pose (grows with travelled distance).
  Covariance6d pose_covariance = Covariance6d::Zero();

  bool reference_changed = false;  ///< this frame became the reference frame for the next ones
  double disparity_offset_px = 0.0;  ///< disparity offset of the rectified pair learnt so far [px]
  /// The motion prediction this frame used (search window, RANSAC start, motion when lost).
  PredictionSource prediction = PredictionSource::None;
  /// The predicted motion (previous <- current camera) of that prediction.
  Eigen::Isometry3d predicted_motion = Eigen::Isometry3d::Identity();
  /// Why not the IMU (e.g. "imu/enabled is false", "the gyro samples stopped 0.5 s before the
  /// frame ..."); with the IMU, a note on bridged rejected samples or empty.
  std::string prediction_reason;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  ///< gyro bias estimate, IMU frame [rad/s]
  StageCounts counts;
  StageTimes times;

  /// 3-D positions of the inlier matches in the current camera frame [m] (for point clouds).
  std::vector<Eigen::Vector3d> inlier_points;
  /// Inlier positions in the current left image and in the reference left image [px] (debug view).
  std::vector<Eigen::Vector2f> inlier_pixels_current;
  std::vector<Eigen::Vector2f> inlier_pixels_reference;

  /// @brief True when the frame produced a motion estimate from image data.
  bool ok() const
  {
    return status == TrackingStatus::Ok;
  }
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_FRAME_RESULT_H
