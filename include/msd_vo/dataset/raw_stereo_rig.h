#ifndef MSD_VO_DATASET_RAW_STEREO_RIG_H
#define MSD_VO_DATASET_RAW_STEREO_RIG_H

#include "msd_vo/core/stereo_camera.h"
#include "msd_vo/dataset/camera_info_file.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <string>

namespace msd_vo
{

/**
 * @brief How the raw (unrectified) cameras of a synthetic stereo pair differ from the ideal,
 *        rectified pair: a wide-angle plumb_bob lens each, a slightly smaller focal length and a
 *        small rotation (the rectification R). Index 0 is the left camera, 1 the right one.
 */
struct RawCameraParams
{
  /// Raw focal length / rectified focal length, (0, 1]: below 1 the raw image sees wider than the
  /// rectified one, so that image_proc's rectified image (P of the rectified pair) has no black border.
  double focal_scale = 0.9;
  /// plumb_bob k1, k2, p1, p2, k3 of each camera. k2 keeps the radial model monotonic (no fold-over
  /// at the image corners): 1 + 3 k1 r^2 + 5 k2 r^4 > 0 for every r when k2 > (3 k1)^2 / 20.
  std::array<std::array<double, 5>, 2> distortion = { { { -0.28, 0.075, 4.0e-4, -3.0e-4, 0.0 },
                                                        { -0.27, 0.07, -3.0e-4, 5.0e-4, 0.0 } } };
  /// Rectification rotation R of each camera (rectified <- raw) as a rotation vector [deg]; about 0.7 deg.
  std::array<std::array<double, 3>, 2> rotation_deg = { { { 0.25, -0.6, 0.3 }, { -0.2, 0.7, -0.35 } } };
  /// Raw principal point minus the rectified one (scaled by focal_scale about the image centre) [px].
  std::array<std::array<double, 2>, 2> principal_offset = { { { 3.5, -2.0 }, { -4.0, 1.5 } } };
  /// The rectified view rendered to make a raw image is at most this many image sizes wide and
  /// high; raw pixels that see beyond it stay black. 1..4
  double max_render_scale = 3.0;

  /// @return empty when valid, otherwise a sentence naming the bad value.
  std::string validate() const;
};

/**
 * @brief A raw stereo rig in front of a rectified pair: the raw calibration of each camera and the
 *        resampling that turns a rendered rectified view into the raw image that camera would see.
 *
 * The rectified pair (@p camera) stays the truth: its P goes into calib.txt and into each raw
 * camera's P, its left camera is the ground truth's. Camera i's raw image at raw pixel u is the
 * rectified scene at cv::undistortPoints(u, K_i, D_i, R_i, P_i) (OpenCV's model: normalise with K,
 * remove the distortion, rotate by R, project with P), which is exactly what image_proc's
 * rectification (cv::initUndistortRectifyMap with the same K, D, R, P) inverts. The rectified view
 * is rendered larger than the image (renderCamera(), renderSize()) so that the raw image, which sees
 * wider, has no black border; rawFromRendered() resamples it (bicubic).
 *
 * Call order: construct once per sequence (computes the maps), then per frame render
 * renderCamera(i) at renderSize(i) and pass the result to rawFromRendered(·, i).
 */
class RawStereoRig
{
public:
  /**
   * @param camera the rectified pair: fx, fy, cx, cy [px], baseline [m]
   * @param size image size of both the raw and the rectified images [px]
   * @param params the raw cameras
   * @throws std::invalid_argument when @p params, @p camera or @p size are invalid
   */
  RawStereoRig(const StereoCamera& camera, cv::Size size, const RawCameraParams& params = RawCameraParams());

  /// @brief The calibration of raw camera @p index (0 left, 1 right) as camera_info: K, D, R, P.
  const CameraInfoCalibration& calibration(int index) const;

  /// @brief Intrinsics of the rectified view to render for camera @p index (fx, fy as the pair, cx, cy shifted).
  const StereoCamera& renderCamera(int index) const;

  /// @brief Size of that view [px].
  cv::Size renderSize(int index) const;

  /**
   * @brief The raw image of camera @p index from its rendered rectified view.
   * @param rendered CV_32FC1 (or CV_8UC1) view of renderCamera(index) at renderSize(index)
   * @param interpolation cv::remap's: bicubic for images; bilinear reproduces a linear function
   *        exactly (OpenCV's bicubic, a = -0.75, is off by up to 0.05 px), e.g. to check the map
   * @return an image of the rig's size and @p rendered's type; pixels outside the view are 0
   */
  cv::Mat rawFromRendered(const cv::Mat& rendered, int index, int interpolation = cv::INTER_CUBIC) const;

  /// @brief Fraction of the raw image of camera @p index that the rendered view covers, 0..1.
  double rawCoverage(int index) const;

  /// @brief Fraction of the rectified image that image_proc fills from inside the raw image of camera @p index, 0..1.
  double rectifiedCoverage(int index) const;

private:
  struct Camera
  {
    CameraInfoCalibration calibration;
    StereoCamera render_camera;
    cv::Size render_size;
    cv::Mat map_x;  // CV_32FC1: per raw pixel, its x in the rendered view [px]
    cv::Mat map_y;
    double raw_coverage = 0.0;
    double rectified_coverage = 0.0;
  };
  const Camera& at(int index) const;

  cv::Size size_;
  std::array<Camera, 2> cameras_;
};

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_RAW_STEREO_RIG_H
