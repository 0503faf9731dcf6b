#ifndef MSD_VO_DATASET_SYNTHETIC_MOTION_H
#define MSD_VO_DATASET_SYNTHETIC_MOTION_H

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace msd_vo
{

/**
 * @brief Where a synthetic rig is, how it turns and how it accelerates at one instant.
 *
 * The body frame is the IMU frame of the synthetic sequences: x forward, y left, z up (REP-103),
 * its origin at the left camera's centre. The left camera's optical frame (x right, y down,
 * z forward) is T_world_body * bodyFromCamera().
 */
struct MotionState
{
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();  ///< body in the town frame (x, y ground, z up) [m]
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();      ///< of the body, in the body frame [rad/s]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();              ///< of the body origin, town frame [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();          ///< of the body origin, town frame, without gravity [m/s^2]

  /// @brief What an ideal accelerometer at the body origin reads: R^T (acceleration - gravity) [m/s^2], body frame.
  Eigen::Vector3d specificForce() const;
};

/// @brief Standard gravity of the synthetic world [m/s^2], along -z.
constexpr double kSyntheticGravity = 9.80665;

/// @brief The rotation of the left camera's optical frame in the body frame (body <- camera).
Eigen::Matrix3d bodyFromCamera();

/**
 * @brief A synthetic rig's motion defined at every time, not only at the frames: the source of the
 *        synthetic IMU (its rates and accelerations are derivatives of this motion, not finite
 *        differences of frame poses). At each frame time its pose equals the frame's ground truth.
 */
class SyntheticMotion
{
public:
  virtual ~SyntheticMotion() = default;

  /// @brief The state at time @p t [s] (frame 0 at t = 0); defined for any t, held or extrapolated outside the drive.
  virtual MotionState stateAt(double t) const = 0;
};

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_SYNTHETIC_MOTION_H
