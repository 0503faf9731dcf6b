#ifndef MSD_VO_DATASET_SYNTHETIC_SEQUENCE_H
#define MSD_VO_DATASET_SYNTHETIC_SEQUENCE_H

#include "msd_vo/core/stereo_camera.h"
#include "msd_vo/dataset/raw_stereo_rig.h"
#include "msd_vo/dataset/imu_data.h"
#include "msd_vo/dataset/synthetic_motion.h"
#include "msd_vo/dataset/synthetic_traffic.h"
#include "msd_vo/dataset/synthetic_world.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Camera effects applied to each rendered image, seeded per frame and camera.
struct PhotometricParams
{
  bool enabled = true;          ///< false: the ideal images, only rounded to 8 bits
  double noise_sigma = 1.0;     ///< Gaussian sensor noise [grey levels], >= 0
  double gain_variation = 0.03; ///< each image's gain is uniform in [1 - g, 1 + g], left and right independent, 0..0.5
  double blur_sigma = 0.4;      ///< Gaussian blur before the noise [px], 0: none
  /// Exposure steps (an auto-exposure that jumps): each frame's exposure, the same in both
  /// cameras, is 1 - s, 1 or 1 + s of the nominal, drawn per frame; 0..0.5, 0: none (no change at all)
  double exposure_step = 0.0;
};

/// @brief Shape of the synthetic drive (street network, speed profile, camera motion).
struct TrajectoryParams
{
  double camera_height = 1.65;     ///< left camera above the road [m]
  double lane_offset = 1.75;       ///< driving line right of the street centre line [m]
  double min_cruise_speed = 8.0;   ///< slowest cruise speed on a straight [m/s]
  double max_cruise_speed = 12.0;  ///< fastest cruise speed on a straight [m/s]
  double turn_speed = 5.0;         ///< speed through a 90 deg turn, +-0.5 at random [m/s]
  double initial_speed = 7.0;      ///< speed at frame 0 [m/s]
  double acceleration = 2.0;       ///< largest acceleration [m/s^2]
  double deceleration = 2.5;       ///< largest braking deceleration [m/s^2]
  int stop_frames = 20;            ///< frames of standing still (identical poses), once; 0: no stop.
                                   ///< Only in sequences of at least 2 * stop_frames + 60 frames.
  double stop_at = 0.4;            ///< braking for the stop starts at this fraction of the duration, 0..1
  double weave_amplitude = 0.3;    ///< lateral weaving within the lane on straights [m]
  double pitch_amplitude = 0.6;    ///< pitch oscillation (road unevenness) [deg]
  double roll_amplitude = 0.4;     ///< roll oscillation [deg]
  double bounce_amplitude = 0.02;  ///< height oscillation [m]
};

/**
 * @brief Everything that defines a synthetic stereo sequence.
 *
 * The defaults give a KITTI-like sequence: 1241x376 px, the KITTI odometry
 * sequence 00 camera (fx = fy = 718.856, cx = 607.1928, cy = 185.2157 px,
 * baseline 0.537 m), 10 Hz, 300 frames, mild photometric effects.
 */
struct SyntheticSequenceOptions
{
  int width = 1241;          ///< image width [px], >= 16
  int height = 376;          ///< image height [px], >= 16
  int frames = 300;          ///< number of stereo frames, >= 1
  std::uint32_t seed = 1;    ///< seed of the town, the drive and the photometric effects
  double rate = 10.0;        ///< frame rate [Hz], > 0
  StereoCamera camera = kittiCamera();  ///< intrinsics [px] and baseline [m]
  PhotometricParams photometric;
  TrajectoryParams trajectory;
  TownParams town;
  RenderParams render;
  /// Write the images of raw cameras (RawStereoRig: wide-angle distortion, rectification rotation)
  /// instead of the rectified ones, and their calibration files (camera_info_0.yaml, _1.yaml).
  bool raw = false;
  RawCameraParams raw_camera;  ///< the raw cameras, when raw
  SyntheticImuParams imu;  ///< the IMU of the rig (imu.txt); off by default

  /// @brief The KITTI odometry sequence 00 camera.
  static StereoCamera kittiCamera();

  /**
   * @brief Cuts the images to @p new_width x @p new_height px from their middle: the principal
   *        point moves with the cut, the focal length and the baseline stay (a smaller view of
   *        the same camera, e.g. for fast tests).
   */
  void cropImages(int new_width, int new_height);

  /**
   * @brief Checks every field.
   * @return empty when valid, otherwise a sentence naming the bad value.
   */
  std::string validate() const;
};

/// @brief The drive through the synthetic town and the town's street plan.
struct SyntheticTrajectory
{
  std::vector<double> times;                    ///< frame times from 0 [s]
  std::vector<Eigen::Isometry3d> T_world_left;  ///< left camera (optical frame) in the town frame (x, y ground, z up)
  std::vector<StreetSegment> streets;           ///< street centre lines, input of SyntheticWorld::makeTown
  double path_length = 0.0;                     ///< sum of the camera's moves from frame to frame [m]
  std::size_t stationary_frames = 0;            ///< frames whose pose equals the previous or the next one
  /// The same drive at every time (the source of the synthetic IMU); its pose at times[i] is
  /// T_world_left[i] * bodyFromCamera()^T, to rounding.
  std::shared_ptr<const SyntheticMotion> motion;
  /// Cars driving through the town (the traffic scenario); each frame renders them where they are
  /// at its time (worldWithTraffic). Empty: a town without traffic.
  std::vector<TrafficCar> traffic;

  /// @brief Poses of the left camera in the frame of camera 0 (KITTI poses.txt convention).
  std::vector<Eigen::Isometry3d> groundTruth() const;
};

/**
 * @brief Makes the drive: straights and smooth 90 deg turns (alternating left and right, so the
 *        path never crosses itself), speed changes, slow turns, one full stop, lane weaving,
 *        pitch, roll and bounce. Deterministic for given options.
 * @throws std::invalid_argument when the options do not validate
 */
SyntheticTrajectory makeSyntheticTrajectory(const SyntheticSequenceOptions& options);

/**
 * @brief Builds the town along the trajectory's streets and checks that both cameras keep at
 *        least 0.8 m from every obstacle (the traffic included) at every frame.
 * @throws std::runtime_error when a camera comes too close (a bug, or extreme options)
 */
SyntheticWorld makeSyntheticWorld(const SyntheticSequenceOptions& options, const SyntheticTrajectory& trajectory);

/**
 * @brief Applies gain, blur and noise to an ideal image and rounds it to 8 bits.
 * @param ideal CV_32FC1 image from SyntheticWorld::renderView [grey levels]
 * @param params the effects; disabled: only rounding and clamping
 * @param seed seed of this image's gain and noise
 * @param exposure the frame's exposure factor (frameExposure), applied with the gain
 * @return CV_8UC1 image
 */
cv::Mat applyPhotometric(const cv::Mat& ideal, const PhotometricParams& params, std::uint32_t seed,
                         double exposure = 1.0);

/// @brief Exposure factor of frame @p index (PhotometricParams::exposure_step): exactly 1 without
///        exposure steps or with the effects off.
double frameExposure(const SyntheticSequenceOptions& options, std::size_t index);

/**
 * @brief Renders stereo frame @p index with the photometric effects, as written by writeSyntheticSequence.
 * @param left, right receive CV_8UC1 images of options.width x options.height
 */
void renderSyntheticFrame(const SyntheticWorld& world, const SyntheticSequenceOptions& options,
                          const SyntheticTrajectory& trajectory, std::size_t index, cv::Mat& left, cv::Mat& right);

/**
 * @brief Renders stereo frame @p index as the raw cameras of @p rig see it (the rectified scene
 *        resampled through their lens and rotation, RawStereoRig::rawFromRendered), then applies the
 *        photometric effects (noise on the raw pixels, as a sensor has it); as written with options.raw.
 * @param rig made for options.camera and the options' image size
 * @param left, right receive CV_8UC1 images of options.width x options.height
 */
void renderRawSyntheticFrame(const SyntheticWorld& world, const SyntheticSequenceOptions& options,
                             const SyntheticTrajectory& trajectory, const RawStereoRig& rig, std::size_t index,
                             cv::Mat& left, cv::Mat& right);

/// @brief What writeSyntheticSequence produced.
struct SyntheticSequenceSummary
{
  std::size_t frames = 0;             ///< stereo frames written
  double path_length = 0.0;           ///< [m]
  double duration = 0.0;              ///< time of the last frame [s]
  std::size_t stationary_frames = 0;  ///< see SyntheticTrajectory
  std::size_t primitives = 0;         ///< boxes and cylinders in the town
  std::size_t traffic_cars = 0;       ///< cars of the traffic (SyntheticTrajectory::traffic)
  double seconds = 0.0;               ///< wall time taken [s]
};

/**
 * @brief Writes a synthetic sequence in the KITTI odometry layout (see KittiSequence):
 *        image_0/, image_1/ (PNG), calib.txt, times.txt and poses.txt (ground truth), each file atomically.
 *        With options.raw the images are those of the raw cameras, and camera_info_0.yaml and
 *        camera_info_1.yaml (writeCameraInfoFile) hold their calibration; calib.txt and the ground
 *        truth stay those of the rectified pair.
 * @param directory output folder, created if needed
 * @param options the sequence
 * @param force overwrite a non-empty folder (stale images beyond the new frame count are removed)
 * @param progress called after each frame with (frames done, frames in all); may be empty
 * @throws std::invalid_argument when the options do not validate
 * @throws std::runtime_error when the folder is not empty and !force, or a file cannot be written
 */
SyntheticSequenceSummary writeSyntheticSequence(const std::string& directory, const SyntheticSequenceOptions& options,
                                                bool force = false,
                                                const std::function<void(std::size_t, std::size_t)>& progress = {});

/**
 * @brief The same for a trajectory made elsewhere (a scenario of msd_vo/sim/scenarios.h); with
 *        options.imu.enabled also imu.txt (synthesizeImu of trajectory.motion, written last) and
 *        the line Tr_imu_to_cam0 in calib.txt (the IMU is the body frame, at the left camera).
 * @throws std::invalid_argument also when the IMU is enabled and the trajectory has no motion
 */
SyntheticSequenceSummary writeSyntheticSequence(const std::string& directory, const SyntheticSequenceOptions& options,
                                                const SyntheticTrajectory& trajectory, bool force,
                                                const std::function<void(std::size_t, std::size_t)>& progress);

/// @brief The IMU's pose in the left camera frame of the synthetic rigs (a rotation: both at the left camera).
Eigen::Isometry3d syntheticCameraFromImu();

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_SYNTHETIC_SEQUENCE_H
