#ifndef MSD_VO_CORE_STEREO_MOTION_ESTIMATOR_H
#define MSD_VO_CORE_STEREO_MOTION_ESTIMATOR_H

#include "msd_vo/core/stereo_camera.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <limits>
#include <random>
#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Parameters of the frame-to-frame motion estimation (RANSAC + Gauss-Newton).
 *
 * The error of one correspondence is its 4-vector of stereo reprojection residuals
 * (left u, left v, right u, right v) [px].
 */
struct EstimatorParams
{
  int ransac_iterations = 200;          ///< maximum number of minimal 3-point samples drawn [count], >= 1
  int ransac_min_iterations = 50;       ///< samples drawn at least before adaptive termination [count], >= 0
  double ransac_confidence = 0.999;     ///< probability of drawing one all-inlier sample that stops RANSAC
                                        ///< early, in (0, 1]; 1 draws all ransac_iterations samples [-]
  double min_sample_spread_px = 5.0;    ///< a sample is degenerate when the smallest height of the triangle
                                        ///< of its left image points is below this (too close or collinear) [px]
  double inlier_threshold_px = 1.0;     ///< inlier when the Euclidean norm of the 4 residuals is below this [px]
  int min_inliers = 8;                  ///< fewer inliers -> status RansacFailed [count], >= 3
  int max_iterations = 20;              ///< Gauss-Newton iterations per solve [count], >= 1
  double convergence_step = 1e-8;       ///< a solve has converged when |delta| falls below this [m, rad mixed]
  int refinement_rounds = 3;            ///< at most this many (solve on inliers, re-select inliers) rounds
                                        ///< after RANSAC [count], >= 1
  bool robust_final = false;            ///< Huber weights in the refinement on the inliers
  double huber_threshold_px = 1.0;      ///< Huber kernel width on the (whitened, see below) residual norm,
                                        ///< used with robust_final [px]
  /// Noise of the reference observations the points were triangulated from, relative to the noise of
  /// the current observations [-], >= 0. 0: every residual has covariance s^2 I (points exact).
  /// > 0: residual i has covariance s^2 (I + ratio^2 A_i G_i G_i^T A_i^T), G_i the Jacobian of the
  /// triangulation (triangulationJacobian), A_i = d residual / d point_ref; the refinement and the
  /// covariance are weighted by its inverse. 1 suits points triangulated from the previous pair by the
  /// same detector. G takes v from the left image (a v averaged over both images is a little less
  /// noisy than modelled). RANSAC's inlier test stays unweighted.
  double reference_noise_ratio = 1.0;
  /// Final Gauss-Newton over the motion AND the inlier 3-D points, with all four observations of each
  /// point (reference left/right and current left/right): a two-frame bundle adjustment. Treating
  /// points triangulated from noisy disparities as exact biases the translation (depth is a convex
  /// function of disparity); refining them with the motion removes most of that bias, and its
  /// covariance (the motion block of the inverse, by the Schur complement) includes their
  /// uncertainty. Used when every inlier carries its reference observations (ref_left, ref_right).
  bool joint_refinement = true;
  /// With joint_refinement: also estimate a disparity offset of the rectified pair, a shift of every
  /// right-image u coordinate [px] that imperfect rectification leaves (a few tenths of a pixel bias
  /// every depth, far points most, and so the scale of the translation). Observable only when the
  /// camera moves through points at several depths; the caller accumulates it over frames (see
  /// StereoOdometry) and passes that as a prior.
  bool estimate_disparity_offset = true;
  /// With estimate_disparity_offset: also estimate a scale error of the right image about the
  /// principal point, as a left/right focal length ratio off by k / cx gives (k [px]: how far it
  /// moves a right u at the image's left border, u = 0; a correction moves every right u by
  /// k (u - cx) / cx). It biases the depth of the points on either image side in opposite
  /// directions, and so the rotation about the vertical axis of every frame pair. Observable like
  /// the offset; the refinement is solved once more with it as an unknown and reports it
  /// (MotionEstimate::right_scale_px), while the motion keeps the correction the observations
  /// carry: the caller accumulates the scale and applies it (see StereoOdometry).
  bool estimate_right_scale = true;
  /// Calibration factor multiplying the covariance at a residual of 0.2 px [-], > 0. The normal
  /// equations assume independent pixel errors; real matches share errors (calibration,
  /// refinement, the disparity offset) that do not average out over a hundred inliers. 20 was
  /// calibrated on the first half of KITTI raw 2011_09_26_drive_0001 against its GPS/INS ground
  /// truth moved to the image times (mean NEES 132 -> 6.6 as a constant factor); 28 since the
  /// refiner's descent was mended on 2026-12-24 (first half 5.8 with the exponents below).
  double covariance_scale = 28.0;
  /// The factor grows as (residual / 0.2 px) to this power [-], 0-10 (0: constant); see
  /// covarianceCalibration(). Fitted on the first half of the synthetic street, to the nearest 0.5:
  /// 3 with the 7x7 refinement patch (a constant factor of 20 left its NEES at 1.1, 3 gave 7.2
  /// frame-to-frame), 3.5 with the 5x5 patch since 2026-12-24 (5.9; the KITTI frames read 5.8),
  /// 3 with the mended descent and the scale 28 (6.4; 4.5 with 2.5).
  double covariance_residual_exponent = 3.0;
  /// A motion that owes more than this share of its information along some direction to a single
  /// inlier fails as Unverifiable, in (0, 1] (1: no check): no other point can confirm that one,
  /// and a point on a moving object would then move the estimate unnoticed (a truck hiding all of
  /// the static scene but a few far points). The share is the largest eigenvalue of H^-1 H_i,
  /// H the motion's normal matrix, H_i the inlier's part of it. On the KITTI clips it stays below
  /// 0.4, on the synthetic drives and EuRoC below 0.91; the frames of the synthetic truck that
  /// rested on a point of it read above 0.999.
  double max_point_information_share = 0.99;
  double residual_std_floor_px = 0.05;  ///< lower bound on the residual standard deviation used for the
                                        ///< covariance, keeps it positive definite on noise-free data [px], > 0
  unsigned int seed = 42;               ///< RANSAC random seed (std::mt19937), applied at every estimate()

  /**
   * @brief Checks the ranges documented above.
   * @return empty when valid, otherwise a sentence naming the bad field and its allowed range.
   */
  std::string validate() const;
};

/// @brief One 3-D to stereo 2-D correspondence between the reference and the current frame.
struct StereoCorrespondence
{
  Eigen::Vector3d point_ref = Eigen::Vector3d::Zero();  ///< triangulated point, reference left camera frame [m]
  Eigen::Vector2d left = Eigen::Vector2d::Zero();       ///< observation in the current left image [px]
  Eigen::Vector2d right = Eigen::Vector2d::Zero();      ///< observation in the current right image [px]
  /// Observations in the reference left and right images that point_ref was triangulated from [px];
  /// NaN when unknown (then EstimatorParams::joint_refinement is skipped).
  Eigen::Vector2d ref_left = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector2d ref_right = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// @brief What earlier frames know of a correction of the right image (the disparity offset or the
/// scale, estimate_disparity_offset / estimate_right_scale), relative to the correction already
/// applied to the observations.
struct CorrectionPrior
{
  double mean_px = 0.0;      ///< the correction the earlier frames expect on top of the applied one [px]
  double information = 0.0;  ///< how well they know it [1/px^2]; 0: no prior
};

/// @brief Outcome of StereoMotionEstimator::estimate().
enum class EstimateStatus
{
  Ok,
  InvalidInput,           ///< camera, parameters or prior not valid (see reason)
  TooFewCorrespondences,  ///< fewer than max(3, min_inliers) finite correspondences
  RansacFailed,           ///< no sample reached min_inliers (or all samples degenerate)
  NotConverged,           ///< final Gauss-Newton did not converge, or its normal equations are singular
  Unverifiable            ///< one inlier carries the motion along some direction (max_point_information_share)
};

/// @brief Short name of a status ("ok", "invalid_input", ...), for messages and logs.
const char* toString(EstimateStatus status);

/// @brief Frame-to-frame motion with its uncertainty.
struct MotionEstimate
{
  EstimateStatus status = EstimateStatus::InvalidInput;
  std::string reason;  ///< empty when status is Ok, otherwise why it failed
  /// T_cur_ref: maps points from the reference left camera frame to the current one [m].
  /// On failure: the prior (identity when the prior is not finite).
  Eigen::Isometry3d cur_from_ref = Eigen::Isometry3d::Identity();
  /// Covariance of delta = [rho; phi] [m^2, m rad, rad^2], the left perturbation of cur_from_ref
  /// (see applyLeftPerturbation), expressed in the current left camera frame. Symmetric positive
  /// definite when status is Ok; kUnknownVariance * identity otherwise.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  std::vector<int> inliers;  ///< indices into the input used in the final solve, ascending
  double rms_error_px = 0.0;  ///< RMS of the inlier residuals (over all 4 per point) after the final solve [px]
  int valid_correspondences = 0;   ///< input correspondences with finite values [count]
  int ransac_iterations_run = 0;   ///< RANSAC iterations run (<= ransac_iterations) [count]
  int gauss_newton_iterations = 0; ///< Gauss-Newton iterations of the refinement, all rounds [count]
  /// Disparity offset correction estimated on this frame [px] (estimate_disparity_offset): the right
  /// u observations fit best shifted by minus this; it includes the prior (CorrectionPrior). 0 when
  /// not estimated.
  double disparity_offset_px = 0.0;
  /// Information of disparity_offset_px from this frame's data alone [1/px^2]; 0 when not estimated.
  double disparity_offset_information = 0.0;
  /// Right-image scale correction estimated on this frame (estimate_right_scale) [px at u = 0]:
  /// the right u observations fit best moved by minus this times (u - cx) / cx; it includes the
  /// prior (CorrectionPrior). 0 when not estimated.
  double right_scale_px = 0.0;
  /// Information of right_scale_px from this frame's data alone [1/px^2]; 0 when not estimated.
  double right_scale_information = 0.0;
  /// The largest share of the motion's information along any direction that one inlier gives
  /// (see EstimatorParams::max_point_information_share) [0, 1]; 0 when not reached.
  double largest_point_share = 0.0;
  /// That inlier (an index into the input) when the status is Unverifiable, otherwise -1.
  int dominant_point = -1;

  /// Variance reported on every axis when the estimate failed [m^2 or rad^2].
  static constexpr double kUnknownVariance = 1e6;
};

/// @brief Result of a Gauss-Newton solve on a chosen subset of correspondences.
struct SubsetSolution
{
  bool converged = false;  ///< step fell below convergence_step within max_iterations
  int iterations = 0;      ///< Gauss-Newton iterations run [count]
  Eigen::Isometry3d cur_from_ref = Eigen::Isometry3d::Identity();  ///< the solution T_cur_ref
  /// J^T J at the solution, J = d residual / d delta, delta = [rho; phi] [px^2/m^2, px^2/(m rad), px^2/rad^2]
  Eigen::Matrix<double, 6, 6> normal_matrix = Eigen::Matrix<double, 6, 6>::Zero();
  double squared_error_px2 = 0.0;  ///< sum of the squared residuals at the solution [px^2]
  int points_used = 0;  ///< subset points in front of the camera at the solution [count]
};

/**
 * @brief Applies a left perturbation to a motion.
 *
 * R <- Exp(phi) R, t <- Exp(phi) t + rho, so a point moves as X_cur <- Exp(phi) X_cur + rho.
 * @param delta [rho; phi]: translation [m] then rotation vector [rad], in the frame cur_from_ref maps to
 * @param cur_from_ref the motion to perturb
 */
Eigen::Isometry3d applyLeftPerturbation(const Eigen::Matrix<double, 6, 1>& delta,
                                        const Eigen::Isometry3d& cur_from_ref);

/**
 * @brief Inverse of applyLeftPerturbation: the delta with estimate = applyLeftPerturbation(delta, reference).
 *
 * Use it for the error of an estimate against ground truth in the covariance's parameterisation
 * (NEES = delta^T covariance^-1 delta).
 * @return [rho; phi]: translation [m] then rotation vector [rad]
 */
Eigen::Matrix<double, 6, 1> leftPerturbationBetween(const Eigen::Isometry3d& estimate,
                                                    const Eigen::Isometry3d& reference);

/**
 * @brief Frame-to-frame stereo motion: RANSAC over minimal 3-point samples, each solved by
 * Gauss-Newton on the stereo reprojection error, then Gauss-Newton on the inliers; the final
 * normal equations give the covariance.
 *
 * Covariance of delta: Sigma = c * s^2 * (J^T W J)^-1 over the n final inliers, with
 * c = covarianceCalibration(s^2, covariance_scale, covariance_residual_exponent) and
 * s^2 = max(sum r^T W r / (4 n - 6), residual_std_floor_px^2) the estimated variance of one image
 * coordinate and W = I (reference_noise_ratio = 0) or each point's information matrix (see
 * EstimatorParams::reference_noise_ratio). With Huber weights (robust_final) they multiply W.
 *
 * Not thread-safe: it keeps the random generator and scratch buffers between calls (one
 * estimator per thread). The result does not depend on earlier calls: the generator is
 * re-seeded from params.seed at every estimate().
 */
class StereoMotionEstimator
{
public:
  /// Points closer than this to the current camera plane count as behind it [m].
  static constexpr double kMinDepth = 1e-3;

  /// @param params validated at every estimate(); invalid values give status InvalidInput
  explicit StereoMotionEstimator(const EstimatorParams& params = EstimatorParams());

  const EstimatorParams& params() const
  {
    return params_;
  }

  /**
   * @brief Estimates T_cur_ref from 3-D points of the reference frame and their current stereo observations.
   * @param camera the rectified stereo calibration of the current frame
   * @param data correspondences; ones with a non-finite value are ignored (never inliers)
   * @param prior initial guess for cur_from_ref, e.g. identity or the previous motion (constant velocity)
   * @param offset_prior with estimate_disparity_offset: the prior of this frame's disparity offset
   *        correction, relative to the offset the observations are corrected by (information 0 = no prior)
   * @param scale_prior with estimate_right_scale: the prior of this frame's right-image scale correction
   * @return the motion, its covariance and statistics; never throws, never contains NaN
   */
  MotionEstimate estimate(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                          const Eigen::Isometry3d& prior, const CorrectionPrior& offset_prior = CorrectionPrior(),
                          const CorrectionPrior& scale_prior = CorrectionPrior());

  /**
   * @brief Stereo reprojection residual of one correspondence and its Jacobian.
   * @param camera stereo calibration
   * @param correspondence the point and its current observations
   * @param cur_from_ref the motion at which to evaluate
   * @param residual out: [projectLeft(X_cur) - left; projectRight(X_cur) - right] [px]
   * @param jacobian out (may be null): d residual / d delta, delta = [rho; phi] as in applyLeftPerturbation
   *        [px/m, px/rad]
   * @return false (outputs untouched) when X_cur = cur_from_ref * point_ref has Z < kMinDepth or the
   *         residual is not finite
   */
  static bool residual(const StereoCamera& camera, const StereoCorrespondence& correspondence,
                       const Eigen::Isometry3d& cur_from_ref, Eigen::Vector4d* residual,
                       Eigen::Matrix<double, 4, 6>* jacobian);

  /**
   * @brief The rotation alone, the translation held at @p start's: for a frame whose full motion
   *        cannot be verified (status Unverifiable), the far points still measure the rotation.
   *
   * Gauss-Newton on the rotation over @p candidates, then the candidates within
   * inlier_threshold_px are selected again, for at most refinement_rounds rounds (weighted as the
   * refinement, without the joint refinement).
   * @param candidates indices into data, e.g. an Unverifiable estimate's inliers without its dominant
   *        point (no robust loss: a gross outlier among them would pull the first solve)
   * @param start the rotation to start from and the translation to keep (e.g. the prediction's)
   * @return Ok with cur_from_ref = (the rotation, start's translation), the rotation's covariance
   *         (kUnknownVariance on the translation, no coupling) and the inliers; RansacFailed when
   *         fewer than min_inliers remain, NotConverged when the solve does not converge
   */
  MotionEstimate estimateRotation(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                                  const std::vector<int>& candidates, const Eigen::Isometry3d& start) const;

  /**
   * @brief Jacobian of StereoCamera::triangulate(u_left, v, u_left - u_right) at a triangulated point.
   * @param camera stereo calibration
   * @param point the triangulated point in the camera's left frame [m], Z > 0
   * @return d point / d (u_left, v, u_right) [m/px]
   */
  static Eigen::Matrix3d triangulationJacobian(const StereoCamera& camera, const Eigen::Vector3d& point);

  /**
   * @brief Unweighted Gauss-Newton on a subset, as used for RANSAC samples and the refinement.
   * @param indices into data; out-of-range indices are ignored, points behind the camera are skipped
   * @param initial starting motion
   * @return converged is false also when fewer than 3 points are usable or the normal equations are singular
   */
  SubsetSolution solveSubset(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                             const std::vector<int>& indices, const Eigen::Isometry3d& initial) const;

private:
  /// J^T W J, J^T W r and the weighted squared error of a subset at one motion.
  struct NormalEquations
  {
    Eigen::Matrix<double, 6, 6> jtj;
    Eigen::Matrix<double, 6, 1> jtr;
    double squared_error = 0.0;      ///< sum of r^T W r [px^2]
    double raw_squared_error = 0.0;  ///< sum of r^T r [px^2]
    int used = 0;
  };

  /// Each used point's (weighted) part of J^T W J and its index into the data.
  struct PointBlocks
  {
    std::vector<Eigen::Matrix<double, 6, 6>, Eigen::aligned_allocator<Eigen::Matrix<double, 6, 6>>> information;
    std::vector<int> index;
  };

  /// weighted: apply the refinement's weights (robust_final, reference_noise_ratio); RANSAC samples use none.
  /// blocks: when given, filled with every used point's part.
  NormalEquations accumulate(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                             const int* indices, int count, const Eigen::Isometry3d& cur_from_ref, bool weighted,
                             PointBlocks* blocks = nullptr) const;
  bool gaussNewton(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data, const int* indices,
                   int count, bool weighted, Eigen::Isometry3d* cur_from_ref, int* iterations) const;
  /// Counts the valid points whose residual norm is below the threshold; sums their squared errors if asked.
  int countInliers(const StereoCamera& camera, const Eigen::Isometry3d& cur_from_ref, double* squared_error) const;
  void selectInliers(const StereoCamera& camera, const Eigen::Isometry3d& cur_from_ref,
                     std::vector<int>* inliers) const;
  bool degenerateSample(const std::vector<StereoCorrespondence>& data, const int* sample) const;
  /// The largest share of the motion's information along any direction that one point gives:
  /// max over i of the largest eigenvalue of H^-1 H_i, H = @p total (the sum of the blocks' H_i).
  /// 1 when H is singular; *point: that point's index into the data (-1 when none).
  static double largestPointShare(const PointBlocks& blocks, const Eigen::Matrix<double, 6, 6>& total, int* point);
  /// c * s^2 of the class comment (calibratedResidualVariance() with this estimator's floor and calibration).
  double covarianceFactor(double squared_error, double dof) const;
  struct JointSolution
  {
    Eigen::Isometry3d cur_from_ref = Eigen::Isometry3d::Identity();  ///< in: the start; out: the solution
    Eigen::Matrix<double, 6, 6> information;  ///< motion block of the normal equations, points (and offset) eliminated
    double offset = 0.0;                      ///< disparity offset correction [px]
    double offset_information = 0.0;          ///< of offset, this frame only [1/px^2]
    double scale = 0.0;                       ///< right-image scale correction [px at u = 0]
    double scale_information = 0.0;           ///< of scale, this frame only [1/px^2]
    double squared_error = 0.0;               ///< sum of the eight squared residuals of every point [px^2]
    double dof = 0.0;                         ///< residuals minus unknowns
    int iterations = 0;
  };
  /// Two-frame bundle adjustment of the motion, the inlier points and (optionally) the disparity
  /// offset (joint_refinement), then (estimate_right_scale) the same with the right-image scale
  /// as an unknown too, for its scale and scale_information only. False when the first cannot
  /// run or does not converge.
  bool refineJointly(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                     const std::vector<int>& inliers, const CorrectionPrior& offset_prior,
                     const CorrectionPrior& scale_prior, JointSolution* solution);
  /// refineJointly() with G global parameters: the motion and the offset (7, solved to
  /// convergence), and the scale (8, one step from the 7's solution: scale and scale_information).
  template <int G>
  bool refineJointlyWith(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                         const std::vector<int>& inliers, const CorrectionPrior& offset_prior,
                         const CorrectionPrior& scale_prior, JointSolution* solution);

  EstimatorParams params_;
  std::mt19937 rng_;
  std::vector<int> valid_;  ///< indices of the finite correspondences of the current call
  PointBlocks point_blocks_;  ///< the final solve's, for largestPointShare()
  /// valid_ as columns X, Y, Z [m] (reference frame), cx - u_left, cy - v_left, cx - u_right, cy - v_right [px]
  Eigen::Matrix<double, Eigen::Dynamic, 7> columns_;
  std::vector<Eigen::Vector3d> joint_points_;  ///< points being refined by refineJointly()
  /// Per point of refineJointly(): inverse point block, point-motion block and point gradient.
  std::vector<Eigen::Matrix3d, Eigen::aligned_allocator<Eigen::Matrix3d>> joint_point_inverse_;
  std::vector<Eigen::Matrix<double, 7, 3>, Eigen::aligned_allocator<Eigen::Matrix<double, 7, 3>>> joint_cross_;
  std::vector<Eigen::Matrix<double, 8, 3>, Eigen::aligned_allocator<Eigen::Matrix<double, 8, 3>>> joint_cross_scale_;
  std::vector<Eigen::Vector3d> joint_point_gradient_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_STEREO_MOTION_ESTIMATOR_H
