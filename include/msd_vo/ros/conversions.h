#ifndef MSD_VO_ROS_CONVERSIONS_H
#define MSD_VO_ROS_CONVERSIONS_H

#include "msd_vo/OdometryInfo.h"
#include "msd_vo/core/frame_result.h"
#include "msd_vo/core/stereo_camera.h"

#include <Eigen/Geometry>
#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <opencv2/core.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>

#include <boost/array.hpp>
#include <boost/make_shared.hpp>

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Conversions between ROS messages and the core's plain types, free of node handles so that
 *        a gtest without a ROS master can check them.
 *
 * Frames: "camera" is the left camera's optical frame (x right, y down, z forward), the frame of
 * the left image's header; "base" is base_frame_id; "odom" is base at the first frame (REP-105).
 * T_a_b is the pose of frame b in frame a (it maps b coordinates to a coordinates).
 */

/// Smallest variance put on the diagonal of a published covariance [m^2, rad^2, (m/s)^2, (rad/s)^2]:
/// the core reports an exact zero on the first frame, which consumers (e.g. EKFs) reject.
constexpr double kCovarianceFloor = 1e-9;

/**
 * @brief Reads the calibration of a rectified stereo pair from two camera_info messages.
 *
 * Uses the projection matrices only: fx = P[0], fy = P[5], cx = P[2], cy = P[6],
 * baseline = -P_right[3] / P_right[0]. For rectified images P is the whole calibration; K and D
 * describe the raw images and are all zero in the output of some KITTI converters.
 * @param left, right camera_info of the left and right rectified image
 * @param camera receives the calibration (only when the result is empty)
 * @return empty when usable, otherwise a sentence naming the message (left/right camera_info), the
 *         field and what to fix
 */
std::string stereoCameraFromInfo(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right,
                                 StereoCamera& camera);

/**
 * @brief Checks that a camera_info was made for images of the size received.
 *
 * A camera_info without a size (width = height = 0, as some drivers publish) passes. Binning and a
 * region of interest are not supported: P must be that of the full rectified image.
 * @param info camera_info of @p image
 * @param image the image it came with
 * @param side "left" or "right", for the message
 * @return empty when usable, otherwise a sentence naming both sizes and what to publish instead
 */
std::string checkInfoSize(const sensor_msgs::CameraInfo& info, const sensor_msgs::Image& image, const char* side);

/// @brief True when a distortion coefficient of @p info is non-zero (the image is then not rectified).
bool hasDistortion(const sensor_msgs::CameraInfo& info);

/// Largest deviation of R^T R from the identity, and of det R from +1, that checkRawCalibration()
/// accepts: calibration files store R with 6 to 9 digits, a matrix that is no rotation is off by far more.
constexpr double kRotationTolerance = 1e-3;

/**
 * @brief Checks the fields of a camera_info that describe the raw camera: D and R.
 *
 * msd_vo reads P only, but a D of the wrong length for its distortion_model or an R that is no
 * rotation is a broken calibration (a rectifier such as image_proc would fail or warp the image with
 * it), so such a set is rejected rather than trusted. D: empty (no distortion) or exactly 5 values
 * for plumb_bob, 8 for rational_polynomial, 4 for equidistant; other models are not checked. R: all
 * zero (not filled in, as K by some KITTI converters), or a rotation: R^T R = I and det R = +1
 * within kRotationTolerance, every entry finite.
 * @param info a left or right camera_info
 * @return empty when usable, otherwise a sentence naming the field, the values found and what to fix
 */
std::string checkRawCalibration(const sensor_msgs::CameraInfo& info);

/// @brief True for the encodings toMono8() accepts.
bool isSupportedEncoding(const std::string& encoding);

/**
 * @brief Gives the 8-bit grey image that the core needs.
 *
 * mono8 and 8UC1 are shared without a copy; bgr8, rgb8, bgra8 and rgba8 are converted to grey by
 * cv_bridge; mono16 and 16UC1 are scaled linearly, grey = value * 255 / mono16_max, saturated at
 * 255 (mono16_max = 65535 for the full 16-bit range, 4095 for a 12-bit sensor). Anything else
 * (float depth images, Bayer patterns, ...) is rejected.
 * @param msg the image message
 * @param mono16_max the 16-bit value that maps to white [grey levels of the 16-bit image], > 0
 * @param grey receives the image (CV_8UC1); it may share @p msg's buffer and keeps it alive
 * @return empty when converted, otherwise a sentence naming the encoding and what to publish instead
 */
std::string toMono8(const sensor_msgs::ImageConstPtr& msg, double mono16_max, cv_bridge::CvImageConstPtr& grey);

/**
 * @brief Expresses a camera pose or motion in the base frame: T_base_cam * camera * T_base_cam^-1.
 * @param T_base_cam pose of the camera in the base frame
 * @param camera a transform between two camera poses (e.g. the core's pose: camera in the camera
 *        frame of the first frame)
 * @return the same transform between the corresponding base poses (e.g. base in odom)
 */
Eigen::Isometry3d cameraToBase(const Eigen::Isometry3d& T_base_cam, const Eigen::Isometry3d& camera);

/// @brief Inverse of cameraToBase(): T_base_cam^-1 * base * T_base_cam.
Eigen::Isometry3d baseToCamera(const Eigen::Isometry3d& T_base_cam, const Eigen::Isometry3d& base);

/**
 * @brief Moves a covariance of a right perturbation from the camera frame to the base frame.
 * @param T_base_cam pose of the camera in the base frame
 * @param camera_covariance (x, y, z, rx, ry, rz) covariance, perturbation in the camera frame
 * @return Ad * camera_covariance * Ad^T with Ad = adjoint(T_base_cam) (msd_vo/core/se3.h)
 */
Covariance6d covarianceCameraToBase(const Eigen::Isometry3d& T_base_cam, const Covariance6d& camera_covariance);

/**
 * @brief Rotates the translation and the rotation blocks of a 6x6 covariance: R6 * C * R6^T with
 *        R6 = diag(R, R), e.g. from the body frame to the axes of the parent frame.
 */
Covariance6d rotateCovariance(const Eigen::Matrix3d& R, const Covariance6d& covariance);

/**
 * @brief Copies a covariance into a ROS message array (row-major), made safe to publish.
 *
 * Symmetrised; diagonal entries below @p floor raised to it. A matrix with a non-finite entry is
 * replaced by @p fallback_variance on the diagonal.
 */
void toRosCovariance(const Covariance6d& covariance, double floor, double fallback_variance,
                     boost::array<double, 36>& out);

/**
 * @brief The constant body twist that moves a frame by @p motion in @p dt: log(motion) / dt.
 * @param motion pose of the frame at the end of the interval in the frame at its start
 * @param dt length of the interval [s]; <= 0 or non-finite gives a zero twist
 * @return linear [m/s] and angular [rad/s] velocity, in the moving frame
 */
geometry_msgs::Twist motionToTwist(const Eigen::Isometry3d& motion, double dt);

/**
 * @brief Builds the nav_msgs/Odometry of a processed frame: base in odom, twist in base (REP-105).
 *
 * Pose = cameraToBase(T_base_cam, result.pose). Pose covariance: result.pose_covariance moved to
 * the base frame, then rotated onto the odom axes (nav_msgs: the pose and its covariance are given
 * in header.frame_id). Twist = motionToTwist(cameraToBase(T_base_cam, result.motion), dt), its
 * covariance result.motion_covariance / dt^2 moved to the base frame (child_frame_id). Every
 * covariance goes through toRosCovariance().
 * @param result the core's output for the frame
 * @param T_base_cam pose of the left camera in the base frame
 * @param dt time since the previous frame that was published [s]; <= 0: first frame, zero twist
 * @param header stamp of the left image, frame_id = odom frame
 * @param child_frame_id the base frame
 * @param fallback_variance variance published when a covariance is not finite [m^2, rad^2]
 */
nav_msgs::Odometry makeOdometryMsg(const FrameResult& result, const Eigen::Isometry3d& T_base_cam, double dt,
                                   const std_msgs::Header& header, const std::string& child_frame_id,
                                   double fallback_variance);

/**
 * @brief Copies status, counts and times of @p result into the ~info message.
 * @param wrapper_ms the wrapper's own time for this frame [ms]
 * @param latency_ms publishing time minus image stamp [ms]
 */
OdometryInfo makeInfoMsg(const FrameResult& result, const std_msgs::Header& header, double wrapper_ms,
                         double latency_ms);

/**
 * @brief An unorganised PointCloud2 with float32 fields x, y, z.
 * @param points 3-D points [m] in header.frame_id
 */
sensor_msgs::PointCloud2 makePointCloud(const std::vector<Eigen::Vector3d>& points, const std_msgs::Header& header);

/**
 * @brief The debug view: the grey image in colour, each inlier's flow from its position in the
 *        reference frame to its current position as a line, the current position as a circle.
 * @param grey the current left image (CV_8UC1)
 * @return a CV_8UC3 image, BGR
 */
cv::Mat drawFeatures(const cv::Mat& grey, const FrameResult& result);

}  // namespace msd_vo

#endif  // MSD_VO_ROS_CONVERSIONS_H
