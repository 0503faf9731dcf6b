#ifndef MSD_VO_CORE_SE3_H
#define MSD_VO_CORE_SE3_H

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace msd_vo
{

/// @brief The cross-product matrix [v]x, so that skew(v) * w = v.cross(w).
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v)
{
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/**
 * @brief Adjoint of a rigid transform for tangent vectors ordered (translation, rotation), the
 *        order of ROS covariances: T * Exp(e) = Exp(adjoint(T) * e) * T.
 */
inline Eigen::Matrix<double, 6, 6> adjoint(const Eigen::Isometry3d& t)
{
  Eigen::Matrix<double, 6, 6> ad = Eigen::Matrix<double, 6, 6>::Zero();
  ad.topLeftCorner<3, 3>() = t.linear();
  ad.topRightCorner<3, 3>() = skew(t.translation()) * t.linear();
  ad.bottomRightCorner<3, 3>() = t.linear();
  return ad;
}

/// @brief The same transform with its rotation snapped back onto SO(3) (via a normalised quaternion).
inline Eigen::Isometry3d orthonormalized(const Eigen::Isometry3d& t)
{
  Eigen::Isometry3d out = t;
  out.linear() = Eigen::Quaterniond(t.linear()).normalized().toRotationMatrix();
  return out;
}

}  // namespace msd_vo

#endif  // MSD_VO_CORE_SE3_H
