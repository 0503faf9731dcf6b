#ifndef MSD_VO_CORE_WINDOW_NORMAL_EQUATIONS_H
#define MSD_VO_CORE_WINDOW_NORMAL_EQUATIONS_H

#include "msd_vo/core/stereo_camera.h"
#include "msd_vo/core/window_bundle_adjuster.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/StdVector>

#include <vector>

namespace ceres
{
class LossFunction;
}

namespace msd_vo
{

/**
 * @brief The normal equations of a window's stereo reprojection error, linearised at given poses
 *        and points, with the points eliminated by the Schur complement: the reduced camera
 *        system over the keyframes but the oldest (the gauge).
 *
 * Hand-written because Ceres does not expose the reduced camera system its Schur solvers build; it
 * serves the window's marginal covariance and msd_vo's own Levenberg-Marquardt (WindowParams::solver).
 * Each observation's residual and Jacobians are StereoReprojectionFactor's at a zero correction, so a
 * pose step e is a right perturbation: world_from_cam * Exp(e). The robust loss enters as the
 * iteratively reweighted least-squares weight rho'(|r|^2) of each observation, whose fixed point is
 * that of the robust cost.
 */
class WindowNormalEquations
{
public:
  using Poses = std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>>;
  using Points = std::vector<Eigen::Vector3d, Eigen::aligned_allocator<Eigen::Vector3d>>;

  /**
   * @param observations of the problem; only those of points in `used` take part
   * @param used per point: whether it is part of the problem (seen by two keyframes or more)
   * @param keyframes number of poses; @param loss robust loss or nullptr (not owned, outlives this)
   */
  WindowNormalEquations(const StereoCamera& camera, const std::vector<WindowObservation>& observations,
                        const std::vector<bool>& used, int keyframes, const ceres::LossFunction* loss);

  /// @brief 0.5 sum of rho(|r|^2) at the given state (Ceres' cost); false when a point cannot be
  ///        projected (behind a camera) or a residual is not finite.
  bool cost(const Poses& poses, const Points& points, double* cost) const;

  /// @brief Residuals, weights and Jacobians at the given state, and its cost; false as cost().
  bool linearise(const Poses& poses, const Points& points);

  /// @return the cost at the last linearise()
  double linearisedCost() const
  {
    return cost_;
  }

  /**
   * @brief The reduced camera system of the last linearisation, every diagonal element of the
   *        Gauss-Newton matrix (pose and point blocks) scaled by 1 + damping (Marquardt).
   * @return false when a point's block cannot be inverted
   */
  bool reduce(double damping);

  /// @brief The reduced camera matrix (6 (keyframes - 1) square) of the last reduce().
  const Eigen::MatrixXd& reducedMatrix() const
  {
    return reduced_;
  }

  /**
   * @brief The step of the damped system of the last reduce(): the reduced system solved for the
   *        poses, then each point back-substituted.
   * @param pose_steps 6 per keyframe, keyframe 0's zero; @param point_steps 3 per point, 0 when unused
   * @return false when the reduced matrix is not positive definite or the step not finite
   */
  bool step(Eigen::VectorXd* pose_steps, Eigen::VectorXd* point_steps) const;

  /// @brief The decrease of the linearised weighted cost that the step predicts (> 0 for a descent).
  double predictedDecrease(const Eigen::VectorXd& pose_steps, const Eigen::VectorXd& point_steps) const;

private:
  using Matrix46 = Eigen::Matrix<double, 4, 6>;
  using Matrix43 = Eigen::Matrix<double, 4, 3>;
  using Matrix63 = Eigen::Matrix<double, 6, 3>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;

  /// The cost, and with `store` each observation's linearisation kept there.
  bool evaluate(const Poses& poses, const Points& points, WindowNormalEquations* store, double* cost) const;

  StereoCamera camera_;
  const std::vector<WindowObservation>& observations_;
  const ceres::LossFunction* loss_;
  int keyframes_;
  int points_;
  std::vector<int> order_;        // indices of the used observations, grouped by point
  std::vector<int> order_keyframe_;  // the keyframe of each order_ entry
  std::vector<int> point_start_;     // order_[point_start_[p] .. point_start_[p + 1]) observe point p

  // Per observation (indexed like observations_), from the last linearise().
  std::vector<Eigen::Vector4d, Eigen::aligned_allocator<Eigen::Vector4d>> residual_;
  std::vector<double> weight_;
  std::vector<Matrix46, Eigen::aligned_allocator<Matrix46>> pose_jacobian_;
  std::vector<Matrix43, Eigen::aligned_allocator<Matrix43>> point_jacobian_;
  std::vector<Matrix63, Eigen::aligned_allocator<Matrix63>> coupling_;  // w J_pose^T J_point
  double cost_ = 0.0;

  // From the last reduce().
  Eigen::MatrixXd reduced_;
  Eigen::VectorXd reduced_gradient_;
  std::vector<Eigen::Matrix3d, Eigen::aligned_allocator<Eigen::Matrix3d>> point_inverse_;  // damped
  std::vector<Eigen::Vector3d, Eigen::aligned_allocator<Eigen::Vector3d>> point_gradient_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_WINDOW_NORMAL_EQUATIONS_H
