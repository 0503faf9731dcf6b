#ifndef MSD_VO_DATASET_CAMERA_INFO_FILE_H
#define MSD_VO_DATASET_CAMERA_INFO_FILE_H

#include <array>
#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief The calibration of one raw camera, field for field what a sensor_msgs/CameraInfo holds
 *        (without ROS: the dataset layer writes and reads it).
 *
 * Pixel convention of OpenCV and ROS: pixel centres at integer coordinates. Frames: the raw
 * camera's optical frame and the rectified one (the frame of the ground truth) share their origin;
 * R rotates raw into rectified coordinates, x_rect = R x_raw.
 */
struct CameraInfoCalibration
{
  std::string camera_name;                    ///< e.g. "image_0"
  int width = 0;                              ///< image width [px], > 0
  int height = 0;                             ///< image height [px], > 0
  std::array<double, 9> K{};                  ///< raw camera matrix, row-major [px]
  std::string distortion_model = "plumb_bob"; ///< plumb_bob (D = k1, k2, p1, p2, k3) or rational_polynomial (8)
  std::vector<double> D;                      ///< distortion coefficients of the raw image
  std::array<double, 9> R{};                  ///< rectification rotation (rectified <- raw), row-major
  std::array<double, 12> P{};                 ///< projection of the rectified image, row-major [px]; the
                                              ///< right camera's P[3] = -fx * baseline [px m]
};

/**
 * @brief Name of the raw calibration file of camera @p index (0 left = image_0/, 1 right = image_1/)
 *        in a sequence folder of raw images, beside calib.txt: camera_info_0.yaml, camera_info_1.yaml.
 */
inline std::string cameraInfoFileName(int index)
{
  return "camera_info_" + std::to_string(index) + ".yaml";
}

/**
 * @brief Writes a calibration in the YAML layout of ROS camera calibration files
 *        (camera_calibration_parsers: image_width, image_height, camera_name, camera_matrix,
 *        distortion_model, distortion_coefficients, rectification_matrix, projection_matrix, each
 *        matrix as rows, cols, data), so that a camera driver's camera_info_url can load it.
 *        Numbers are written with 13 significant digits in the C locale; atomically.
 * @throws std::runtime_error naming the file when it cannot be written
 */
void writeCameraInfoFile(const std::string& path, const CameraInfoCalibration& calibration);

/**
 * @brief Reads a file in the layout writeCameraInfoFile() writes (any ROS camera calibration YAML).
 * @throws std::runtime_error naming the file and the field: unreadable or not YAML, a field missing,
 *         a matrix with the wrong rows, cols or number of values, a value that is not a finite number,
 *         a size that is not positive, a D whose length does not fit distortion_model (plumb_bob 5,
 *         rational_polynomial 8)
 */
CameraInfoCalibration readCameraInfoFile(const std::string& path);

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_CAMERA_INFO_FILE_H
