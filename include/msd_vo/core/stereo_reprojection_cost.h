#ifndef MSD_VO_CORE_STEREO_REPROJECTION_COST_H
#define MSD_VO_CORE_STEREO_REPROJECTION_COST_H

#include "msd_vo/core/stereo_camera.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <ceres/rotation.h>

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
