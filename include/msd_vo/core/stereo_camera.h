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
