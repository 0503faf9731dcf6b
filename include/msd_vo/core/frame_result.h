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
  UnverifiableMotion,  ///< one point carries the motion along some direction (estimator/max_point_information_share)
};

/// @brief Lower-case name of a status, e.g. "too_few_matches" (used in logs, CSV and ROS messages).
const char* toString(TrackingStatus status);

/// @brief What the sliding window (local bundle adjustment) did with a frame.
enum class WindowStatus
{
  Off,                 ///< window_size 1, or the frame was not tracked: frame-to-frame only
  NotKeyframe,         ///< tracked against the last keyframe, no refinement on this frame
  Refined,             ///< a keyframe: the window was solved and its newest pose is this frame's
  TooFewPoints,        ///< fallback: too few points seen by two keyframes or more
  NotFinite,           ///< fallback: non-finite input or result
  SolverFailed,        ///< fallback: the solver reported a failure
  NotConverged,        ///< fallback: no convergence within window/max_iterations
  TooLargeCorrection,  ///< fallback: the refinement moved the newest keyframe beyond the bounds
};

/// @brief Lower-case name of a window status, e.g. "too_few_points" (logs, CSV, ROS messages).
const char* toString(WindowStatus status);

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
  double window_ms = 0.0;    ///< sliding window: track bookkeeping, local bundle adjustment, its covariance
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
  /// Disparity offset of the rectified pair learnt so far [px] (applied beyond
  /// odometry/disparity_offset_min_px).
  double disparity_offset_px = 0.0;
  /// Right-image scale correction learnt so far [px at u = 0] (estimator/estimate_right_scale;
  /// applied beyond odometry/right_scale_deadband_px).
  double right_scale_px = 0.0;
  /// Brightness of the current left image over the reference keyframe's: the median ratio of the
  /// matched patches' mean grey levels, a gain (exposure step) between the two; 1 when no match
  /// measured it. Refinements across a change of refinement/gain_change_threshold or more use
  /// normalised cross-correlation.
  double exposure_change = 1.0;
  /// The largest share of the motion's information along one direction that one inlier gave
  /// (estimator/max_point_information_share; above it the frame is UnverifiableMotion) [0, 1];
  /// 0 when no motion was estimated or the check is off.
  double point_share = 0.0;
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

  /// Sliding window: what it did with this frame; on a fallback the frame keeps its
  /// frame-to-frame estimate and window_reason says why.
  WindowStatus window_status = WindowStatus::Off;
  std::string window_reason;
  int window_keyframes = 0;   ///< keyframes in the solved window [count]
  int window_points = 0;      ///< points in the solved window [count]
  int window_iterations = 0;  ///< solver iterations [count]
  int window_rejected_tracks = 0;  ///< tracks that left the window after it (window/outlier_threshold_px) [count]
  /// observations that left the window after it (window/outlier_median_factor) [count]
  int window_rejected_observations = 0;
  /// Track age of the inliers: the number of frames a feature has been matched through, counted
  /// over the chain of reference frames, this frame included (2: seen in the reference and now); a
  /// rejoined track goes on from the number of window keyframes that saw it, plus one.
  double track_age_mean = 0.0;
  double track_age_median = 0.0;
  /// Inliers that continued a track the reference keyframe had lost (window/rejoin_tracks_px) [count].
  int rejoined_tracks = 0;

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
