#ifndef MSD_VO_CORE_WINDOW_BUNDLE_ADJUSTER_H
#define MSD_VO_CORE_WINDOW_BUNDLE_ADJUSTER_H

#include "msd_vo/core/frame_result.h"
#include "msd_vo/core/stereo_camera.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/StdVector>

#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Parameters of the sliding window of keyframes and its local bundle adjustment.
struct WindowParams
{
  /// Keyframes in the window [count]: 1 turns the window off (the frame-to-frame pipeline as it
  /// always was, bit for bit); N > 1 refines the last N keyframes and the points they see after
  /// every new keyframe. The keyframes are the reference frames (odometry/reference_min_flow_px).
  int window_size = 8;
  /// Refine each new observation of a track against the track's patch where it was born (one scene
  /// point per track); otherwise the positions of each frame pair's own refinement are used, whose
  /// current left position is the integer corner.
  bool anchor_tracks = true;
  /// ... with the patch scaled by how much larger the point looks than where the track was born
  /// (the ratio of the observation's disparity to the birth's; scaledPatch()), so that the
  /// comparison follows a point the camera drives towards. Better in translation on nine of eleven
  /// rendered drives and on kitti_raw_0001, worse on `exposure --seed 3` and kitti_odom06_0050
  /// (README, Sliding window, "Scaling a track's patch"); false: the pipeline before it.
  bool scale_track_patches = true;
  /// Bucketing keeps the already tracked matches of a block first (the longest tracks first), the
  /// most similar ones after them, so that tracks grow longer.
  bool prefer_tracked = false;
  /// A track enters the refinement when this many keyframes of the window have seen it [count],
  /// 2 up to window_size. 3 leaves out the tracks seen by the last two keyframes only (README,
  /// Sliding window: better on both KITTI clips' translation, worse on the synthetic drives).
  int min_track_keyframes = 2;
  /// After a refinement, a track with an observation whose stereo reprojection error (norm of the
  /// 4 residuals) exceeds this leaves the window for good, every observation of it, and later ones
  /// are ignored: a moving object or a match that jumped to another point [px]; 0 keeps every track.
  double outlier_threshold_px = 0.0;
  /// After a refinement, an observation whose stereo reprojection error exceeds this many times
  /// the median over the window's observations (and 0.5 px at least, so that exact observations
  /// stay) leaves the window; the track keeps its other observations and later ones [-]. Relative
  /// to the median, the bound follows the images' noise (a median of 0.13 px on the rendered
  /// drives, 0.28 px on the KITTI clips). 8 was the best on the rendered drives and is level on the
  /// KITTI clips (README, Sliding window, "Dropping observations that do not fit"); 0 keeps every
  /// observation.
  double outlier_median_factor = 8.0;
  /// ... applied only when the window holds at least this many points [count]. In a sparse window
  /// the observation that fits worst can be the one that carries the translation (a near point),
  /// and dropping it costs more than the rule gains (README, Sliding window, "Dropping observations
  /// that do not fit"); 0 applies it to every window.
  int outlier_min_points = 100;
  /// An inlier whose reference keypoint has no track yet continues a window track that the
  /// reference keyframe did not see, when that track's refined point projects into the reference
  /// keyframe within this of the inlier's reference observation, in the left and the right image
  /// [px]; the nearest pairs first, each track once. 0 starts a new track for every such inlier.
  double rejoin_tracks_px = 1.0;
  /// ... and (with anchor_tracks) when the track's patch, refined in the reference images, lands
  /// within this of where the frame pair's own refinement put the reference observation [px].
  double rejoin_max_shift_px = 0.25;
  std::string loss = "cauchy";     ///< robust loss of the reprojection error: huber, cauchy or none
  double loss_scale_px = 1.0;     ///< scale of the robust loss [px]
  int max_iterations = 10;        ///< Levenberg-Marquardt iterations per refinement [count]
  /// Converged when an iteration changes the cost by less than this fraction [-]; not converged
  /// within max_iterations is a fallback.
  double function_tolerance = 1e-3;
  /// Minimiser: ceres (Ceres' Levenberg-Marquardt with linear_solver) or own_schur (msd_vo's own
  /// Levenberg-Marquardt on the dense reduced camera system, WindowNormalEquations).
  std::string solver = "own_schur";
  /// Linear solver of each Ceres step: dense_schur or sparse_schur (both eliminate the points first).
  std::string linear_solver = "dense_schur";
  /// Fewer points seen by two keyframes or more, or fewer observations of the newest keyframe, than
  /// this: the window is not solved and the frame keeps its frame-to-frame estimate [count].
  int min_points = 20;
  /// The refinement may move the newest keyframe at most this far from its frame-to-frame estimate
  /// [m]; more is taken as a failure (fallback, never a jump).
  double max_correction_m = 0.5;
  double max_correction_deg = 2.0;  ///< the same for its rotation [deg]
  /// With the window: the motion covariance of a refined keyframe is the window's marginal of the
  /// motion since the previous keyframe (otherwise the two-frame estimate's, as without the window).
  bool window_covariance = true;
  /// Calibration factor of the window covariance at a residual of 0.2 px [-], > 0 (see
  /// covarianceCalibration() and estimator/covariance_scale).
  double covariance_scale = 28.0;
  /// The factor grows as (residual / 0.2 px) to this power [-], 0-10 (0: constant). Fitted on the
  /// first half of the synthetic street, to the nearest 0.5: 3.5 with the 7x7 refinement patch
  /// (NEES 0.8 with a constant 20, 6.3 with 3.5), 4.5 with the 5x5 patch since 2026-12-24 (6.1),
  /// 3.5 with the mended refiner descent and the scale 28 (5.7; 4.3 with 3).
  double covariance_residual_exponent = 3.5;

  /// @return empty when consistent, otherwise what to change.
  std::string validate() const;
};

/// @brief One observation of a window point by a window keyframe.
struct WindowObservation
{
  int keyframe = 0;  ///< index into WindowProblem::poses
  int point = 0;     ///< index into WindowProblem::points
  Eigen::Vector2d left = Eigen::Vector2d::Zero();   ///< left image [px]
  Eigen::Vector2d right = Eigen::Vector2d::Zero();  ///< right image, disparity offset removed [px]
};

/// @brief A local bundle adjustment problem: keyframe poses, points and their observations.
struct WindowProblem
{
  /// world <- camera of each keyframe, oldest first; poses[0] is held fixed (the gauge).
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> poses;
  std::vector<Eigen::Vector3d, Eigen::aligned_allocator<Eigen::Vector3d>> points;  ///< world frame [m]
  std::vector<WindowObservation> observations;
};

/// @brief Outcome of WindowBundleAdjuster::solve().
struct WindowSolution
{
  WindowStatus status = WindowStatus::Off;
  std::string reason;  ///< why the status is not Refined (empty when Refined)
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> poses;  ///< refined, as in the problem
  std::vector<Eigen::Vector3d, Eigen::aligned_allocator<Eigen::Vector3d>> points;     ///< refined
  /// Covariance of the motion from the second newest to the newest keyframe (right perturbation of
  /// the newest pose in the second newest frame, order x y z rx ry rz), scaled as the parameters say;
  /// valid when has_covariance.
  Covariance6d motion_covariance = Covariance6d::Identity();
  bool has_covariance = false;
  int iterations = 0;           ///< solver steps computed, accepted or not [count]
  int rejected_tracks = 0;      ///< tracks removed after it (WindowParams::outlier_threshold_px) [count]
  int rejected_observations = 0;  ///< observations removed after it (WindowParams::outlier_median_factor) [count]
  double initial_rms_px = 0.0;  ///< RMS reprojection residual before [px]
  double final_rms_px = 0.0;    ///< and after [px]
};

/**
 * @brief Solves a WindowProblem: stereo reprojection error of every observation in the left and
 *        the right image (StereoReprojectionFactor), the robust loss of WindowParams, the oldest
 *        keyframe fixed, the points eliminated by the Schur complement; with msd_vo's own
 *        Levenberg-Marquardt (WindowParams::solver own_schur, WindowNormalEquations) or Ceres'.
 *        Solved in the oldest keyframe's frame, so the world frame does not change the result.
 *
 * Deterministic (one thread). Never throws: a problem that cannot be solved (too few points,
 * non-finite input or result, solver failure, no convergence, a correction beyond the bounds)
 * gives a status other than Refined, with the reason, and the input poses unchanged.
 */
class WindowBundleAdjuster
{
public:
  explicit WindowBundleAdjuster(const WindowParams& params) : params_(params)
  {
  }

  /// @param problem at least two keyframes; @param camera the rectified stereo calibration
  WindowSolution solve(const StereoCamera& camera, const WindowProblem& problem) const;

private:
  WindowParams params_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_WINDOW_BUNDLE_ADJUSTER_H
