#ifndef MSD_VO_CORE_STEREO_CAMERA_H
#define MSD_VO_CORE_STEREO_CAMERA_H

#include <Eigen/Core>

#include <string>

namespace msd_vo
{

/**
 * @brief Calibration of a rectified stereo pair.
 *
 * Both images share the intrinsics below; the right camera sits at
 * +baseline along the left camera's x axis (optical frame: x right, y down,
 * z forward), so a point at depth Z has disparity u_left - u_right = fx * baseline / Z.
 */
struct StereoCamera
{
  double fx = 0.0;        ///< focal length along x [px]
  double fy = 0.0;        ///< focal length along y [px]
  double cx = 0.0;        ///< principal point x [px]
  double cy = 0.0;        ///< principal point y [px]
  double baseline = 0.0;  ///< distance between the two camera centres [m], > 0

  /**
   * @brief Checks that every value is finite, fx, fy and the baseline are positive.
   * @return empty when valid, otherwise a sentence naming the bad value.
   */
  std::string validate() const;

  /// @brief Projects a point given in the left camera frame [m] into the left image [px].
  Eigen::Vector2d projectLeft(const Eigen::Vector3d& point) const
  {
    return { fx * point.x() / point.z() + cx, fy * point.y() / point.z() + cy };
  }

  /// @brief Projects a point given in the left camera frame [m] into the right image [px].
  Eigen::Vector2d projectRight(const Eigen::Vector3d& point) const
  {
    return { fx * (point.x() - baseline) / point.z() + cx, fy * point.y() / point.z() + cy };
  }

  /**
   * @brief The stereo reprojection residuals of a point and their Jacobian with respect to it.
   * @param point in the left camera frame [m]
   * @param left, right the observed positions [px] (right: with any disparity offset removed)
   * @param min_depth the point must lie farther than this in front of the camera [m]
   * @param residuals predicted minus observed: left u, left v, right u, right v [px]
   * @param jacobian d residuals / d point [px/m]
   * @return false when the point is not farther than min_depth or a residual is not finite
   */
  bool stereoResidual(const Eigen::Vector3d& point, const Eigen::Vector2d& left, const Eigen::Vector2d& right,
                      double min_depth, Eigen::Vector4d* residuals, Eigen::Matrix<double, 4, 3>* jacobian) const
  {
    if (!(point.z() > min_depth))
      return false;
    const double inv_z = 1.0 / point.z();
    const double fx_z = fx * inv_z;
    const double fy_z = fy * inv_z;
    const double v = fy * point.y() * inv_z + cy;
    (*residuals) << fx * point.x() * inv_z + cx - left.x(), v - left.y(),
        fx * (point.x() - baseline) * inv_z + cx - right.x(), v - right.y();
    (*jacobian) << fx_z, 0.0, -fx_z * point.x() * inv_z, 0.0, fy_z, -fy_z * point.y() * inv_z, fx_z, 0.0,
        -fx_z * (point.x() - baseline) * inv_z, 0.0, fy_z, -fy_z * point.y() * inv_z;
    return residuals->allFinite();
  }

  /**
   * @brief Triangulates a rectified stereo observation.
   * @param u_left, v left image position [px]
   * @param disparity u_left - u_right [px], must be > 0
   * @return the point in the left camera frame [m]
   */
  Eigen::Vector3d triangulate(double u_left, double v, double disparity) const
  {
    const double z = fx * baseline / disparity;
    return { (u_left - cx) * z / fx, (v - cy) * z / fy, z };
  }
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_STEREO_CAMERA_H
