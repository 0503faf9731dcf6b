#ifndef MSD_VO_CORE_STEREO_REPROJECTION_COST_H
#define MSD_VO_CORE_STEREO_REPROJECTION_COST_H

#include "msd_vo/core/se3.h"
#include "msd_vo/core/stereo_camera.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>

namespace msd_vo
{

/**
 * @brief Ceres cost functor: the stereo reprojection error of one observation of a 3-D point by
 *        one keyframe of the sliding window (4 residuals: left u, left v, right u, right v [px]).
 *
 * Parameter blocks:
 * - the keyframe's pose correction d = (rho, phi) [m, rad] (6 doubles): the keyframe's pose is
 *   world_from_cam = base * [R(phi) | rho], base the pose the problem was built around. So d is a
 *   right perturbation (the convention of FrameResult's covariances) and needs neither a
 *   LocalParameterization nor a Manifold, which differ between Ceres 1.14 and 2.2;
 * - the point in the world frame [m] (3 doubles).
 *
 * The rectified pair shares v; the right u is fx (x - baseline) / z + cx. Observations of the right
 * image are expected with the learnt disparity offset already removed (as StereoCorrespondence).
 * A point closer than min_depth to the camera plane fails the evaluation (Ceres then rejects the
 * step).
 */
class StereoReprojectionCost
{
public:
  /// Points closer than this to the camera plane cannot be projected [m].
  static constexpr double kMinDepth = 1e-3;

  /**
   * @param camera the rectified stereo calibration
   * @param cam_from_world the base pose's inverse (camera <- world)
   * @param left, right the observation in the left and the (offset-corrected) right image [px]
   */
  StereoReprojectionCost(const StereoCamera& camera, const Eigen::Isometry3d& cam_from_world,
                         const Eigen::Vector2d& left, const Eigen::Vector2d& right)
    : fx_(camera.fx), fy_(camera.fy), cx_(camera.cx), cy_(camera.cy), baseline_(camera.baseline), left_(left), right_(right)
  {
    const Eigen::Matrix3d r = cam_from_world.linear();
    for (int i = 0; i < 3; ++i)
    {
      for (int j = 0; j < 3; ++j)
        rotation_[3 * i + j] = r(i, j);
      translation_[i] = cam_from_world.translation()[i];
    }
  }

  template <typename T>
  bool operator()(const T* const correction, const T* const point, T* residual) const
  {
    // In the base camera frame, then through the correction's inverse: R(phi)^T (y - rho).
    T y[3];
    for (int i = 0; i < 3; ++i)
    {
      y[i] = T(rotation_[3 * i]) * point[0] + T(rotation_[3 * i + 1]) * point[1] + T(rotation_[3 * i + 2]) * point[2] +
             T(translation_[i]) - correction[i];
    }
    const T minus_phi[3] = { -correction[3], -correction[4], -correction[5] };
    T p[3];
    ceres::AngleAxisRotatePoint(minus_phi, y, p);
    if (!(p[2] > T(kMinDepth)))
      return false;
    const T inv_z = T(1.0) / p[2];
    const T v = T(fy_) * p[1] * inv_z + T(cy_);
    residual[0] = T(fx_) * p[0] * inv_z + T(cx_) - T(left_.x());
    residual[1] = v - T(left_.y());
    residual[2] = T(fx_) * (p[0] - T(baseline_)) * inv_z + T(cx_) - T(right_.x());
    residual[3] = v - T(right_.y());
    return true;
  }

private:
  double fx_, fy_, cx_, cy_, baseline_;
  double rotation_[9];  // cam <- world of the base pose, row-major
  double translation_[3];
  Eigen::Vector2d left_;
  Eigen::Vector2d right_;
};

/**
 * @brief The same residual as StereoReprojectionCost with hand-written Jacobians (the window's
 *        solver evaluates them on every iteration; auto-diff took about half of its time).
 *
 * X = R(phi)^T (R0 P + t0 - rho) in the camera; d X / d rho = -R(phi)^T, d X / d P = R(phi)^T R0,
 * d X / d phi = [X]x J_r(phi) with J_r the right Jacobian of SO(3), because
 * R(phi + e) = R(phi) Exp(J_r(phi) e). test_sliding_window checks them against auto-diff and
 * central differences.
 */
class StereoReprojectionFactor : public ceres::SizedCostFunction<4, 6, 3>
{
public:
  StereoReprojectionFactor(const StereoCamera& camera, const Eigen::Isometry3d& cam_from_world,
                           const Eigen::Vector2d& left, const Eigen::Vector2d& right)
    : camera_(camera), cam_from_world_(cam_from_world), left_(left), right_(right)
  {
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override
  {
    const double* d = parameters[0];
    const Eigen::Vector3d rho(d[0], d[1], d[2]);
    const Eigen::Vector3d phi(d[3], d[4], d[5]);
    const Eigen::Vector3d point(parameters[1][0], parameters[1][1], parameters[1][2]);
    const double angle = phi.norm();
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // R(phi)
    if (angle > 0.0)
      rotation = Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
    const Eigen::Vector3d p = rotation.transpose() * (cam_from_world_ * point - rho);
    Eigen::Vector4d r;
    Eigen::Matrix<double, 4, 3> projection;  // d residual / d X
    if (!camera_.stereoResidual(p, left_, right_, StereoReprojectionCost::kMinDepth, &r, &projection))
      return false;
    for (int i = 0; i < 4; ++i)
      residuals[i] = r[i];
    if (jacobians == nullptr)
      return true;
    if (jacobians[0] != nullptr)
    {
      Eigen::Map<Eigen::Matrix<double, 4, 6, Eigen::RowMajor>> j(jacobians[0]);
      j.leftCols<3>() = -projection * rotation.transpose();
      j.rightCols<3>() = projection * skew(p) * rightJacobian(phi);
    }
    if (jacobians[1] != nullptr)
    {
      Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> j(jacobians[1]);
      j = projection * rotation.transpose() * cam_from_world_.linear();
    }
    return true;
  }

private:
  /// J_r(phi) = I - (1 - cos a) / a^2 [phi]x + (a - sin a) / a^3 [phi]x^2 (series below 1e-5 rad).
  static Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& phi)
  {
    const double a = phi.norm();
    const Eigen::Matrix3d k = skew(phi);
    if (a < 1e-5)
      return Eigen::Matrix3d::Identity() - 0.5 * k + k * k / 6.0;
    return Eigen::Matrix3d::Identity() - (1.0 - std::cos(a)) / (a * a) * k + (a - std::sin(a)) / (a * a * a) * k * k;
  }

  StereoCamera camera_;
  Eigen::Isometry3d cam_from_world_;
  Eigen::Vector2d left_;
  Eigen::Vector2d right_;
};

/// @brief world_from_cam = base * [R(phi) | rho] for a correction d = (rho, phi) of StereoReprojectionCost.
inline Eigen::Isometry3d applyRightCorrection(const Eigen::Isometry3d& base, const double* correction)
{
  const Eigen::Vector3d phi(correction[3], correction[4], correction[5]);
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  const double angle = phi.norm();
  if (angle > 0.0)
    delta.linear() = Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
  delta.translation() = Eigen::Vector3d(correction[0], correction[1], correction[2]);
  return base * delta;
}

}  // namespace msd_vo

#endif  // MSD_VO_CORE_STEREO_REPROJECTION_COST_H
