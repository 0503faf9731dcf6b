#ifndef MSD_VO_CORE_GYRO_PREDICTION_H
#define MSD_VO_CORE_GYRO_PREDICTION_H

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <deque>
#include <string>

namespace msd_vo
{

/// @brief Parameters of the IMU-aided motion prediction (YAML section imu/).
struct ImuParams
{
  /// Use the gyro for the rotation of the motion prediction (temporal search window, RANSAC and
  /// Gauss-Newton start); false: constant velocity only, the pipeline of before.
  bool enabled = false;
  /// Camera time = IMU stamp + time_offset [s], for sensors on different clocks; [-1, 1].
  double time_offset = 0.0;
  /// Longest interval without a gyro sample that is bridged (linear interpolation between the
  /// samples, or the first / last rate held at the ends of the samples) [s]; a longer gap makes the
  /// prediction fall back to constant velocity. (0, 1].
  double max_gap = 0.1;
  /// Sensor range: a sample with an angular rate beyond this on any axis is rejected [rad/s]; (0, 1000].
  double max_rate = 35.0;
  /// Weight of one frame's bias observation in the gyro bias estimate: the mean of the first
  /// 1 / bias_adaptation observations, then an exponential average with this weight (a memory of
  /// about 1 / bias_adaptation frames); 0: the bias stays at zero. [0, 1].
  double bias_adaptation = 0.01;
  /// Frames with fewer inliers do not update the bias (only well-tracked frames) [count]; [0, 1e6].
  int bias_min_inliers = 40;
  /// A frame whose gyro rotation differs from the visual one by more than this does not update the
  /// bias (a wrong visual estimate, a gyro fault) [rad]; (0, 1].
  double bias_max_residual = 0.02;
  /// The bias estimate is held within +-max_bias on each axis [rad/s]; (0, 1].
  double max_bias = 0.2;

  /// @return empty when consistent, otherwise what to change.
  std::string validate() const;
};

/// @brief Which motion prediction a frame used.
enum class PredictionSource
{
  None,              ///< no prediction: the first frame, or no motion known yet (wide search window)
  ConstantVelocity,  ///< the last good motion, scaled to the time step
  Imu,               ///< rotation integrated from the gyro, translation from constant velocity
};

/// @brief "none", "constant_velocity" or "imu" (logs, CSV, ROS messages).
const char* toString(PredictionSource source);

/// @brief What addSample() did with a sample.
struct GyroSampleStatus
{
  bool accepted = false;
  /// Why the sample was rejected; for an accepted one a note when it starts a new stream (a gap or
  /// a clock that went backwards); empty otherwise.
  std::string reason;
};

/// @brief Rotation of the left camera between two frame times from the gyro.
struct GyroRotation
{
  bool valid = false;  ///< false: the samples do not cover the interval; see reason
  /// Rotation of the camera at t1 in the camera at t0 (camera_t0 <- camera_t1), bias removed.
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  std::string reason;  ///< why not valid (empty when valid)
  int samples = 0;     ///< samples strictly inside (t0, t1)
};

/**
 * @brief Integrates gyro samples between frame times and estimates the gyro bias from the visual
 *        rotation: the IMU half of the motion prediction. ROS-free; StereoOdometry owns one.
 *
 * Samples are (stamp [s] on the IMU clock, angular rate [rad/s] in the IMU frame); camera time is
 * stamp + ImuParams::time_offset. Call order: setCameraFromImu() once (the IMU's rotation into the
 * left camera's optical frame), then addSample() as samples arrive, in stamp order, and
 * rotationBetween(t0, t1) for a frame interval once the samples up to t1 are in. The rate between
 * two samples is taken as linear in time (each piece integrated by its midpoint rate, i.e. the
 * trapezoid rule); within max_gap of the first or last sample the end rate is held. After a frame
 * whose visual rotation is trusted, updateBias() moves the bias estimate towards the bias that
 * would make the gyro agree with the vision (solved through the integration's bias Jacobian).
 *
 * Rejected samples (addSample returns why): non-finite stamp or rate, |rate| > max_rate on an axis,
 * a stamp equal to or up to 1 s before the newest one (out of order). A stamp more than 1 s before
 * the newest one means the IMU clock restarted (a looping bag): the buffer is cleared and the
 * sample starts it again. Samples older than 10 s before the newest one are dropped (bounded memory).
 */
class GyroIntegrator
{
public:
  explicit GyroIntegrator(const ImuParams& params = ImuParams());

  /// @brief New parameters; keeps the samples and the bias estimate. @throws std::invalid_argument
  void setParams(const ImuParams& params);
  const ImuParams& params() const
  {
    return params_;
  }

  /// @brief Rotation of the IMU frame into the left camera's optical frame (camera <- IMU).
  void setCameraFromImu(const Eigen::Quaterniond& camera_from_imu);
  bool hasCameraFromImu() const
  {
    return has_camera_from_imu_;
  }
  const Eigen::Quaterniond& cameraFromImu() const
  {
    return camera_from_imu_;
  }

  /**
   * @brief Adds one gyro sample.
   * @param stamp IMU clock [s]
   * @param rate angular rate in the IMU frame [rad/s]
   */
  GyroSampleStatus addSample(double stamp, const Eigen::Vector3d& rate);

  /**
   * @brief The camera rotation between two frame times, from the samples and the bias estimate.
   * @param t0, t1 camera times [s], t0 < t1
   */
  GyroRotation rotationBetween(double t0, double t1) const;

  /**
   * @brief Updates the bias estimate from a frame interval whose visual rotation is trusted.
   * @param t0, t1 camera times of the two frames [s]
   * @param visual camera_t0 <- camera_t1 rotation estimated from the images
   * @return true when the observation was used (the gyro covered the interval and agreed within
   *         bias_max_residual)
   */
  bool updateBias(double t0, double t1, const Eigen::Quaterniond& visual);

  /// @brief Drops the samples no longer needed for intervals starting at camera time @p t (keeps the last one before it).
  void discardBefore(double t);

  /// @brief Bias estimate in the IMU frame [rad/s] (subtracted from every sample).
  const Eigen::Vector3d& bias() const
  {
    return bias_;
  }
  void resetBias()
  {
    bias_.setZero();
    bias_observations_ = 0;
  }

  /// @brief Forgets the samples (not the rotation, not the bias).
  void clear()
  {
    samples_.clear();
  }
  std::size_t size() const
  {
    return samples_.size();
  }

private:
  struct Sample
  {
    double stamp;
    Eigen::Vector3d rate;
  };

  /// Integrates the bias-corrected rates over [a, b] (IMU clock). @p rotation: IMU_a <- IMU_b;
  /// @p bias_jacobian: d Log(rotation) / d bias (right perturbation). Returns why not, or empty.
  std::string integrate(double a, double b, Eigen::Quaterniond& rotation, Eigen::Matrix3d& bias_jacobian,
                        int& samples) const;

  ImuParams params_;
  Eigen::Quaterniond camera_from_imu_ = Eigen::Quaterniond::Identity();
  bool has_camera_from_imu_ = false;
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();
  long bias_observations_ = 0;  // used by updateBias so far
  std::deque<Sample> samples_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_GYRO_PREDICTION_H
