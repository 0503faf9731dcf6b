#ifndef MSD_VO_EVAL_MOTION_NEES_H
#define MSD_VO_EVAL_MOTION_NEES_H

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <vector>

namespace msd_vo
{

/// @brief Normalised estimation error squared of the frame-to-frame motions (6 degrees of freedom).
struct MotionNees
{
  std::size_t frames = 0;       ///< motions evaluated
  double mean = 0.0;            ///< mean NEES; 6 when the covariance describes the errors
  double median = 0.0;          ///< median NEES (about 5.35 for a chi-square with 6 dof)
  double mean_translation = 0.0;  ///< mean NEES of the translation block alone (ideal 3)
  double mean_rotation = 0.0;     ///< mean NEES of the rotation block alone (ideal 3)
  double rms_translation_error = 0.0;  ///< [m]
  double rms_rotation_error = 0.0;     ///< [rad]
};

/**
 * @brief NEES of estimated frame-to-frame motions against ground truth.
 *
 * For frame i: error e = (translation, rotation vector) of inverse(est_motion_i) * gt_motion_i,
 * the right perturbation that takes the estimate to the truth (expressed in the current frame,
 * the convention of msd_vo's FrameResult::motion_covariance); NEES_i = e^T Sigma_i^-1 e.
 * @param ground_truth camera-to-world poses, one per frame
 * @param motions estimated motions, motions[i] = pose of frame i in frame i-1 (motions[0] unused)
 * @param covariances covariance of each motion (x y z rx ry rz)
 * @param use which frames to evaluate (e.g. those tracked); frame 0 is never used
 * @throws std::runtime_error when the sizes differ or a used covariance is not positive definite
 */
MotionNees computeMotionNees(const std::vector<Eigen::Isometry3d>& ground_truth,
                             const std::vector<Eigen::Isometry3d>& motions,
                             const std::vector<Eigen::Matrix<double, 6, 6>>& covariances, const std::vector<bool>& use);

/// @brief Ground truth moved to the image times (see retimeQuantisedGroundTruth()).
struct RetimedGroundTruth
{
  bool applied = false;                 ///< the sample times were found and the poses resampled
  double phase = 0.0;                   ///< offset of the sample clock [s]
  double roughness_before = 0.0;        ///< sum of squared speed changes with the image times [m^2/s^2]
  double roughness_after = 0.0;         ///< the same with the sample times [m^2/s^2]
  std::vector<Eigen::Isometry3d> poses; ///< at the image times (the input when not applied)
};

/**
 * @brief Undoes the time quantisation of ground truth that was taken as the nearest sample of a
 *        faster clock (KITTI raw "synced" data: the 100 Hz GPS/INS sample nearest to each image).
 *
 * The pose of frame i then belongs to tau_i = T * round((t_i + phase) / T) - phase, up to T/2
 * away from the image time t_i: at 12 m/s that is 6 cm, more than a stereo odometry's error per
 * frame. The phase is the one (on a 0.1 ms grid) that makes the speed smoothest; when that does
 * not make it at least 10 times smoother, nothing is changed (the ground truth was not
 * quantised). Otherwise the poses are interpolated (linearly, rotations by slerp) at t_i and
 * expressed relative to the first one.
 * @param ground_truth camera-to-world poses, one per frame
 * @param image_times [s], increasing, one per frame
 * @param sample_period period of the ground truth's clock T [s], e.g. 0.01
 */
RetimedGroundTruth retimeQuantisedGroundTruth(const std::vector<Eigen::Isometry3d>& ground_truth,
                                              const std::vector<double>& image_times, double sample_period);

}  // namespace msd_vo

#endif  // MSD_VO_EVAL_MOTION_NEES_H
