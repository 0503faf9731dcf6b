// How the core tests compare poses and covariances: distances between two poses, and bitwise
// equality for the determinism checks.

#ifndef MSD_VO_TEST_CORE_POSE_COMPARISON_H
#define MSD_VO_TEST_CORE_POSE_COMPARISON_H

#include "msd_vo/core/frame_result.h"

#include <Eigen/Geometry>

#include <cstring>

namespace msd_vo
{

/// Distance between the positions of @p a and @p b [m].
inline double translationDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return (a.translation() - b.translation()).norm();
}

/// Angle of the rotation from @p a to @p b [deg].
inline double rotationDistanceDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / 3.14159265358979323846;
}

inline bool bitwiseEqual(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return std::memcmp(a.matrix().data(), b.matrix().data(), sizeof(double) * 16) == 0;
}

inline bool bitwiseEqual(const Covariance6d& a, const Covariance6d& b)
{
  return std::memcmp(a.data(), b.data(), sizeof(double) * 36) == 0;
}

}  // namespace msd_vo

#endif  // MSD_VO_TEST_CORE_POSE_COMPARISON_H
