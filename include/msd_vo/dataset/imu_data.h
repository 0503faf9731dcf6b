#ifndef MSD_VO_DATASET_IMU_DATA_H
#define MSD_VO_DATASET_IMU_DATA_H

#include "msd_vo/dataset/synthetic_motion.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace msd_vo
{

/// @brief One IMU sample as read from or written to a file.
struct ImuSample
{
  double stamp = 0.0;                                 ///< [s], on the clock of times.txt (see ImuParams::time_offset)
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();     ///< angular rate, IMU frame [rad/s]
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();    ///< specific force, IMU frame [m/s^2] (NaN when the file has none)
};

/**
 * @brief Reads an imu.txt (the format make_synthetic_sequence writes).
 *
 * @code
 * # comment lines start with '#'; blank lines are ignored
 * t wx wy wz ax ay az      one sample a line: time [s] (clock of times.txt), angular rate [rad/s]
 *                          and specific force [m/s^2], both in the IMU frame
 * t wx wy wz               (gyro only: accel is NaN)
 * @endcode
 * Values are read as written ("nan" included) in file order: checking them is the odometry's job
 * (GyroIntegrator rejects and reports bad samples).
 * @throws std::runtime_error "file:line: problem" when the file is missing or a line is malformed
 */
std::vector<ImuSample> readImuFile(const std::string& path);

/// @brief Writes @p samples in the format of readImuFile, with a header that documents it; atomically.
void writeImuFile(const std::string& path, const std::vector<ImuSample>& samples, const std::string& frame_note);

/**
 * @brief Reads the gyro and accelerometer of a KITTI raw oxts/ folder.
 *
 * OXTS packets (data/NNNNNNNNNN.txt, 30 numbers: wx, wy, wz are fields 18-20, ax, ay, az fields
 * 12-14, in the IMU frame x forward, y left, z up), their stamps (timestamps.txt,
 * "YYYY-MM-DD HH:MM:SS.fffffffff") and those of the left images (image_00_timestamps.txt in the
 * folder, or ../image_00/timestamps.txt of the KITTI raw layout): stamps become seconds since the
 * first left image, the clock of times.txt.
 * @throws std::runtime_error naming the file and line on anything missing or malformed
 */
std::vector<ImuSample> readKittiOxts(const std::string& oxts_folder);

/**
 * @brief The IMU's pose in the left camera frame from a calib.txt line "Tr_imu_to_cam0: 12 numbers"
 *        (3x4 row-major, camera <- IMU; KITTI raw), the rotation made orthonormal.
 * @return nothing when the file has no such line
 * @throws std::runtime_error when the file is unreadable or the line malformed
 */
std::optional<Eigen::Isometry3d> readImuToCamera(const std::string& calib_path);

/// @brief The calib.txt line "Tr_imu_to_cam0: ..." for @p camera_from_imu (ends with a newline).
std::string imuToCameraLine(const Eigen::Isometry3d& camera_from_imu);

/// @brief Noise of the synthetic IMU: a MEMS unit of the kind found on robots and phones.
struct SyntheticImuParams
{
  bool enabled = false;                  ///< write imu.txt (and Tr_imu_to_cam0 in calib.txt)
  double rate = 200.0;                   ///< sample rate [Hz], 10..2000
  double gyro_noise_density = 0.005;     ///< white noise [rad/s/sqrt(Hz)] (per sample: density * sqrt(rate))
  double gyro_bias_random_walk = 4e-5;   ///< bias random walk [rad/s^2/sqrt(Hz)]
  double gyro_bias_sigma = 0.005;        ///< turn-on bias, each axis drawn from N(0, sigma^2) [rad/s]
  double accel_noise_density = 0.05;     ///< white noise [m/s^2/sqrt(Hz)]
  double accel_bias_random_walk = 1e-3;  ///< bias random walk [m/s^3/sqrt(Hz)]
  double accel_bias_sigma = 0.05;        ///< turn-on bias, each axis N(0, sigma^2) [m/s^2]
  /// The IMU clock: a written stamp is the true time minus this [s], so camera time = stamp + time_offset
  /// (give the same value to imu/time_offset). -1..1.
  double time_offset = 0.0;

  /// @return empty when valid, otherwise the bad field.
  std::string validate() const;
};

/**
 * @brief The IMU of a synthetic rig: exact rates and specific forces from @p motion at @p params.rate,
 *        plus white noise and a random-walk bias (Gaussian, Box-Muller on std::mt19937: the same
 *        numbers on every platform).
 * @param duration samples from t = 0 to t = duration [s] (true time)
 * @param seed seed of the noise and biases
 */
std::vector<ImuSample> synthesizeImu(const SyntheticMotion& motion, double duration, const SyntheticImuParams& params,
                                     std::uint32_t seed);

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_IMU_DATA_H
