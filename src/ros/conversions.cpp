#include "msd_vo/ros/conversions.h"

#include "msd_vo/core/se3.h"

#include <opencv2/imgproc.hpp>
#include <sensor_msgs/distortion_models.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace msd_vo
{

namespace enc = sensor_msgs::image_encodings;

namespace
{

// Two rectified images share fx, fy, cx, cy up to the rounding of the tool that wrote them; a
// larger difference shifts every disparity and so every depth.
constexpr double kIntrinsicsTolerancePx = 0.01;

bool allZero(const boost::array<double, 12>& p)
{
  return std::all_of(p.begin(), p.end(), [](double v) { return v == 0.0; });
}

bool allFinite(const boost::array<double, 12>& p)
{
  return std::all_of(p.begin(), p.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

std::string stereoCameraFromInfo(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right,
                                 StereoCamera& camera)
{
  std::ostringstream why;
  for (const auto* info : { &left, &right })
  {
    const char* side = info == &left ? "left" : "right";
    if (allZero(info->P))
    {
      why << side << " camera_info: P is all zero (uncalibrated camera); publish the projection matrix P of the "
          << "rectified image (for KITTI: P0 and P1 of calib.txt)";
      return why.str();
    }
    if (!allFinite(info->P))
    {
      why << side << " camera_info: P contains a NaN or infinite value; fix the calibration";
      return why.str();
    }
    if (!(info->P[0] > 0.0) || !(info->P[5] > 0.0))
    {
      why << side << " camera_info: P[0] (fx = " << info->P[0] << ") and P[5] (fy = " << info->P[5]
          << ") must be positive; fix the calibration";
      return why.str();
    }
  }
  const struct
  {
    const char* name;
    int index;
  } shared[] = { { "P[0] (fx)", 0 }, { "P[5] (fy)", 5 }, { "P[2] (cx)", 2 }, { "P[6] (cy)", 6 } };
  for (const auto& field : shared)
  {
    if (std::abs(left.P[field.index] - right.P[field.index]) > kIntrinsicsTolerancePx)
    {
      why << "left and right camera_info differ in " << field.name << " (" << left.P[field.index] << " vs "
          << right.P[field.index] << " px): the images are not a rectified pair with zero disparity at "
          << "infinity; rectify both with the same new camera matrix";
      return why.str();
    }
  }
  if (left.P[3] != 0.0)
  {
    why << "left camera_info: P[3] must be 0 for the left camera of a rectified pair (got " << left.P[3]
        << "); are left and right swapped?";
    return why.str();
  }
  if (right.P[7] != 0.0)
  {
    why << "right camera_info: P[7] (Ty = " << right.P[7] << ") is not 0: a vertical stereo pair is not supported";
    return why.str();
  }
  StereoCamera out;
  out.fx = left.P[0];
  out.fy = left.P[5];
  out.cx = left.P[2];
  out.cy = left.P[6];
  out.baseline = -right.P[3] / right.P[0];
  if (!(out.baseline > 0.0) || !std::isfinite(out.baseline))
  {
    why << "right camera_info: P[3] = " << right.P[3] << " gives a baseline of " << out.baseline + 0.0  // not -0
        << " m; P[3] must be -fx * baseline (negative, in px * m), e.g. -386.1 for KITTI; are left and right "
        << "swapped, or was only K filled in?";
    return why.str();
  }
  const std::string bad = out.validate();
  if (!bad.empty())
    return "camera_info: " + bad;
  camera = out;
  return {};
}

std::string checkInfoSize(const sensor_msgs::CameraInfo& info, const sensor_msgs::Image& image, const char* side)
{
  std::ostringstream why;
  const bool binned = info.binning_x > 1 || info.binning_y > 1;
  const sensor_msgs::RegionOfInterest& roi = info.roi;
  const bool cropped = roi.x_offset != 0 || roi.y_offset != 0 ||
                       (roi.width != 0 && roi.width != info.width) || (roi.height != 0 && roi.height != info.height);
  if (binned || cropped)
  {
    why << side << " camera_info has binning (" << info.binning_x << "x" << info.binning_y << ") or a region of "
        << "interest (" << roi.width << "x" << roi.height << " at " << roi.x_offset << ", " << roi.y_offset
        << "), which msd_vo does not support; publish full-resolution rectified images with their own P";
    return why.str();
  }
  if ((info.width == 0 && info.height == 0) || (info.width == image.width && info.height == image.height))
    return {};
  why << side << " camera_info is for " << info.width << "x" << info.height << " px images but the " << side
      << " image is " << image.width << "x" << image.height << " px; publish the camera_info of the rectified "
      << "images actually sent (a scaled image needs a scaled P)";
  return why.str();
}

bool hasDistortion(const sensor_msgs::CameraInfo& info)
{
  return std::any_of(info.D.begin(), info.D.end(), [](double d) { return d != 0.0; });
}

std::string checkRawCalibration(const sensor_msgs::CameraInfo& info)
{
  namespace models = sensor_msgs::distortion_models;
  std::ostringstream why;
  const std::size_t n = info.D.size();
  std::size_t needed = 0;
  const char* names = "";
  if (info.distortion_model == models::PLUMB_BOB)
  {
    needed = 5;
    names = "k1, k2, p1, p2, k3";
  }
  else if (info.distortion_model == models::RATIONAL_POLYNOMIAL)
  {
    needed = 8;
    names = "k1, k2, p1, p2, k3, k4, k5, k6";
  }
  else if (info.distortion_model == models::EQUIDISTANT)
  {
    needed = 4;
    names = "k1, k2, k3, k4";
  }
  if (needed > 0 && n != 0 && n != needed)
  {
    why << "D has " << n << " coefficients, but distortion_model '" << info.distortion_model << "' needs " << needed
        << " (" << names << "), or none for an undistorted camera; fix the camera's calibration file";
    return why.str();
  }
  if (!std::all_of(info.D.begin(), info.D.end(), [](double d) { return std::isfinite(d); }))
  {
    why << "D contains a NaN or infinite value; fix the camera's calibration file";
    return why.str();
  }

  const bool r_zero = std::all_of(info.R.begin(), info.R.end(), [](double v) { return v == 0.0; });
  if (r_zero)
    return {};
  const Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(info.R.data());
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double determinant = R.determinant();
  // Written so that a NaN fails too.
  if (!(orthogonality <= kRotationTolerance) || !(std::abs(determinant - 1.0) <= kRotationTolerance))
  {
    why << "R is not a rotation (R^T R differs from the identity by " << orthogonality << ", det R = " << determinant
        << "; both must be within " << kRotationTolerance << " of the identity and +1): R = [";
    for (std::size_t i = 0; i < info.R.size(); ++i)
      why << (i == 0 ? "" : (i % 3 == 0 ? "; " : ", ")) << info.R[i];
    why << "]; publish the rectification rotation of the calibration (identity for a camera that is not rectified)";
    return why.str();
  }
  return {};
}

bool isSupportedEncoding(const std::string& encoding)
{
  return encoding == enc::MONO8 || encoding == enc::TYPE_8UC1 || encoding == enc::MONO16 ||
         encoding == enc::TYPE_16UC1 || encoding == enc::BGR8 || encoding == enc::RGB8 || encoding == enc::BGRA8 ||
         encoding == enc::RGBA8;
}

std::string toMono8(const sensor_msgs::ImageConstPtr& msg, double mono16_max, cv_bridge::CvImageConstPtr& grey)
{
  if (!msg)
    return "no image";
  if (msg->width == 0 || msg->height == 0)
  {
    std::ostringstream why;
    why << "image is empty (" << msg->width << "x" << msg->height << ")";
    return why.str();
  }
  const std::string& encoding = msg->encoding;
  if (!isSupportedEncoding(encoding))
  {
    return "encoding '" + encoding +
           "' is not supported; publish rectified mono8 (best), mono16, bgr8, rgb8, bgra8 or rgba8 images "
           "(Bayer images: debayer and rectify them with image_proc first)";
  }
  try
  {
    if (encoding == enc::MONO8 || encoding == enc::TYPE_8UC1)
    {
      // 8UC1 is the same memory layout as mono8: share the buffer under the grey name.
      grey = cv_bridge::toCvShare(msg);
    }
    else if (encoding == enc::MONO16 || encoding == enc::TYPE_16UC1)
    {
      // cv_bridge always scales 16 -> 8 bit by 255 / 65535, which leaves a 12-bit sensor's image
      // almost black (FAST thresholds are absolute); the white level is therefore a parameter.
      cv_bridge::CvImageConstPtr wide = cv_bridge::toCvShare(msg);
      cv_bridge::CvImagePtr narrow = boost::make_shared<cv_bridge::CvImage>();
      narrow->header = msg->header;
      narrow->encoding = enc::MONO8;
      wide->image.convertTo(narrow->image, CV_8U, 255.0 / mono16_max);
      grey = narrow;
    }
    else
    {
      grey = cv_bridge::toCvShare(msg, enc::MONO8);
    }
  }
  catch (const cv_bridge::Exception& e)
  {
    return std::string("cv_bridge could not convert the '") + encoding + "' image: " + e.what();
  }
  if (grey->image.type() != CV_8UC1 || grey->image.empty())
    return "conversion to mono8 failed";
  return {};
}

Eigen::Isometry3d cameraToBase(const Eigen::Isometry3d& T_base_cam, const Eigen::Isometry3d& camera)
{
  return T_base_cam * camera * T_base_cam.inverse();
}

Eigen::Isometry3d baseToCamera(const Eigen::Isometry3d& T_base_cam, const Eigen::Isometry3d& base)
{
  return T_base_cam.inverse() * base * T_base_cam;
}

Covariance6d covarianceCameraToBase(const Eigen::Isometry3d& T_base_cam, const Covariance6d& camera_covariance)
{
  const Covariance6d ad = adjoint(T_base_cam);
  return ad * camera_covariance * ad.transpose();
}

Covariance6d rotateCovariance(const Eigen::Matrix3d& R, const Covariance6d& covariance)
{
  Covariance6d r6 = Covariance6d::Zero();
  r6.topLeftCorner<3, 3>() = R;
  r6.bottomRightCorner<3, 3>() = R;
  return r6 * covariance * r6.transpose();
}

void toRosCovariance(const Covariance6d& covariance, double floor, double fallback_variance,
                     boost::array<double, 36>& out)
{
  Covariance6d c = 0.5 * (covariance + covariance.transpose());
  if (!c.allFinite())
    c = Covariance6d::Identity() * fallback_variance;
  for (int i = 0; i < 6; ++i)
  {
    if (!(c(i, i) >= floor))
      c(i, i) = floor;
  }
  for (int r = 0; r < 6; ++r)
  {
    for (int k = 0; k < 6; ++k)
      out[static_cast<std::size_t>(6 * r + k)] = c(r, k);
  }
}

geometry_msgs::Twist motionToTwist(const Eigen::Isometry3d& motion, double dt)
{
  geometry_msgs::Twist twist;
  if (!(dt > 0.0) || !std::isfinite(dt))
    return twist;
  // SE(3) logarithm (Eigen has SO(3)'s only): omega from the angle-axis, v = V(omega)^-1 * t.
  const Eigen::AngleAxisd angle_axis(motion.linear());
  const double theta = angle_axis.angle();
  const Eigen::Vector3d omega = angle_axis.axis() * theta;
  const Eigen::Matrix3d w = skew(omega);
  double c = 1.0 / 12.0;  // the series limit of the coefficient below for theta -> 0
  if (theta > 1e-4)
    c = (1.0 - theta * std::sin(theta) / (2.0 * (1.0 - std::cos(theta)))) / (theta * theta);
  const Eigen::Matrix3d v_inverse = Eigen::Matrix3d::Identity() - 0.5 * w + c * w * w;
  const Eigen::Vector3d v = v_inverse * motion.translation();
  twist.linear.x = v.x() / dt;
  twist.linear.y = v.y() / dt;
  twist.linear.z = v.z() / dt;
  twist.angular.x = omega.x() / dt;
  twist.angular.y = omega.y() / dt;
  twist.angular.z = omega.z() / dt;
  return twist;
}

nav_msgs::Odometry makeOdometryMsg(const FrameResult& result, const Eigen::Isometry3d& T_base_cam, double dt,
                                   const std_msgs::Header& header, const std::string& child_frame_id,
                                   double fallback_variance)
{
  nav_msgs::Odometry odom;
  odom.header = header;
  odom.child_frame_id = child_frame_id;

  const Eigen::Isometry3d pose = cameraToBase(T_base_cam, result.pose);
  odom.pose.pose = tf2::toMsg(pose);
  const Covariance6d pose_cov_base = covarianceCameraToBase(T_base_cam, result.pose_covariance);
  toRosCovariance(rotateCovariance(pose.linear(), pose_cov_base), kCovarianceFloor, fallback_variance,
                  odom.pose.covariance);

  // Without an interval (the first frame, after a reset) the twist says nothing: zero with the
  // failure variance, so that an EKF fusing velocities does not lock onto a standstill.
  const bool has_interval = dt > 0.0 && std::isfinite(dt);
  Covariance6d twist_cov = Covariance6d::Identity() * fallback_variance;
  if (has_interval)
  {
    odom.twist.twist = motionToTwist(cameraToBase(T_base_cam, result.motion), dt);
    twist_cov = covarianceCameraToBase(T_base_cam, result.motion_covariance) / (dt * dt);
  }
  toRosCovariance(twist_cov, kCovarianceFloor, fallback_variance, odom.twist.covariance);
  return odom;
}

OdometryInfo makeInfoMsg(const FrameResult& result, const std_msgs::Header& header, double wrapper_ms,
                         double latency_ms)
{
  OdometryInfo info;
  info.header = header;
  info.status = toString(result.status);
  info.reason = result.reason;
  info.ok = result.ok();
  info.reference_changed = result.reference_changed;
  info.disparity_offset_px = result.disparity_offset_px;
  info.right_scale_px = result.right_scale_px;
  info.exposure_change = result.exposure_change;
  info.point_share = result.point_share;
  info.prediction = toString(result.prediction);
  info.prediction_reason = result.prediction_reason;
  for (int k = 0; k < 3; ++k)
    info.gyro_bias[k] = result.gyro_bias[k];
  info.window_status = toString(result.window_status);
  info.window_reason = result.window_reason;
  info.window_keyframes = result.window_keyframes;
  info.window_points = result.window_points;
  info.window_iterations = result.window_iterations;
  info.window_rejected_tracks = result.window_rejected_tracks;
  info.window_rejected_observations = result.window_rejected_observations;
  info.track_age_mean = result.track_age_mean;
  info.track_age_median = result.track_age_median;
  info.rejoined_tracks = result.rejoined_tracks;
  info.corners_left = result.counts.corners_left;
  info.corners_right = result.counts.corners_right;
  info.stereo_matches = result.counts.stereo_matches;
  info.temporal_matches = result.counts.temporal_matches;
  info.circular_matches = result.counts.circular_matches;
  info.bucketed_matches = result.counts.bucketed_matches;
  info.inliers = result.counts.inliers;
  info.detect_ms = result.times.detect_ms;
  info.describe_ms = result.times.describe_ms;
  info.match_ms = result.times.match_ms;
  info.estimate_ms = result.times.estimate_ms;
  info.window_ms = result.times.window_ms;
  info.total_ms = result.times.total_ms;
  info.wrapper_ms = wrapper_ms;
  info.latency_ms = latency_ms;
  return info;
}

sensor_msgs::PointCloud2 makePointCloud(const std::vector<Eigen::Vector3d>& points, const std_msgs::Header& header)
{
  sensor_msgs::PointCloud2 cloud;
  cloud.header = header;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(points.size());
  sensor_msgs::PointCloud2Iterator<float> x(cloud, "x");
  sensor_msgs::PointCloud2Iterator<float> y(cloud, "y");
  sensor_msgs::PointCloud2Iterator<float> z(cloud, "z");
  for (const Eigen::Vector3d& p : points)
  {
    *x = static_cast<float>(p.x());
    *y = static_cast<float>(p.y());
    *z = static_cast<float>(p.z());
    ++x;
    ++y;
    ++z;
  }
  return cloud;
}

cv::Mat drawFeatures(const cv::Mat& grey, const FrameResult& result)
{
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  const std::size_t n = result.inlier_pixels_current.size();
  const bool has_reference = result.inlier_pixels_reference.size() == n;
  for (std::size_t i = 0; i < n; ++i)
  {
    const cv::Point2f current(result.inlier_pixels_current[i].x(), result.inlier_pixels_current[i].y());
    if (has_reference)
    {
      const cv::Point2f reference(result.inlier_pixels_reference[i].x(), result.inlier_pixels_reference[i].y());
      cv::line(colour, reference, current, cv::Scalar(255, 128, 0), 1, cv::LINE_AA);
    }
    cv::circle(colour, current, 3, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
  }
  return colour;
}

}  // namespace msd_vo
