// Conversions of the ROS layer, without a ROS master: camera_info -> StereoCamera, image
// encodings, pose / covariance / twist frame changes with a known base <- camera transform.

#include "msd_vo/core/se3.h"
#include "msd_vo/ros/conversions.h"
#include "msd_vo/ros/parameter_loader.h"

#include <gtest/gtest.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace
{

using msd_vo::Covariance6d;

constexpr double kPi = 3.14159265358979323846;

// KITTI odometry sequence 00: fx = fy = 718.856, cx = 607.1928, cy = 185.2157 px, baseline 0.537 m.
sensor_msgs::CameraInfo kittiInfo(bool right)
{
  sensor_msgs::CameraInfo info;
  info.width = 1241;
  info.height = 376;
  info.P = { 718.856, 0.0, 607.1928, right ? -718.856 * 0.537 : 0.0, 0.0, 718.856, 185.2157, 0.0, 0.0, 0.0, 1.0, 0.0 };
  return info;  // K, R and D stay zero, as written by common KITTI converters
}

// The usual mounting of a camera on a robot: optical z forward = base x, optical x right = base -y,
// optical y down = base -z; 1.2 m above and 0.5 m ahead of base_link.
Eigen::Isometry3d opticalMount()
{
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0.5, 0.0, 1.2);
  return T;
}

Eigen::Isometry3d makePose(const Eigen::Vector3d& rotation_vector, const Eigen::Vector3d& translation)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (rotation_vector.norm() > 0.0)
    T.linear() = Eigen::AngleAxisd(rotation_vector.norm(), rotation_vector.normalized()).toRotationMatrix();
  T.translation() = translation;
  return T;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v)
{
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// SE(3) exponential with (translation, rotation) ordering, for checking the adjoint.
Eigen::Isometry3d expSE3(const Eigen::Matrix<double, 6, 1>& e)
{
  const Eigen::Vector3d rho = e.head<3>();
  const Eigen::Vector3d phi = e.tail<3>();
  const double theta = phi.norm();
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (theta > 1e-12)
  {
    const Eigen::Matrix3d W = skew(phi);
    V += (1.0 - std::cos(theta)) / (theta * theta) * W + (theta - std::sin(theta)) / (theta * theta * theta) * W * W;
    T.linear() = Eigen::AngleAxisd(theta, phi / theta).toRotationMatrix();
  }
  T.translation() = V * rho;
  return T;
}

Covariance6d randomCovariance(std::mt19937& rng)
{
  std::normal_distribution<double> normal(0.0, 1.0);
  Covariance6d A;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      A(r, c) = normal(rng);
  return A * A.transpose() * 1e-3 + Covariance6d::Identity() * 1e-4;
}

sensor_msgs::ImagePtr makeImage(const std::string& encoding, int width, int height, int channels, int bytes)
{
  auto msg = boost::make_shared<sensor_msgs::Image>();
  msg->encoding = encoding;
  msg->width = static_cast<unsigned>(width);
  msg->height = static_cast<unsigned>(height);
  msg->step = static_cast<unsigned>(width * channels * bytes);
  msg->data.assign(msg->step * msg->height, 0);
  return msg;
}

TEST(CameraInfo, KZeroPSetGivesTheKittiCamera)
{
  msd_vo::StereoCamera camera;
  ASSERT_EQ(msd_vo::stereoCameraFromInfo(kittiInfo(false), kittiInfo(true), camera), "");
  EXPECT_DOUBLE_EQ(camera.fx, 718.856);
  EXPECT_DOUBLE_EQ(camera.fy, 718.856);
  EXPECT_DOUBLE_EQ(camera.cx, 607.1928);
  EXPECT_DOUBLE_EQ(camera.cy, 185.2157);
  EXPECT_NEAR(camera.baseline, 0.537, 1e-12);
}

TEST(CameraInfo, RejectsZeroBaselineAndSaysWhatToFix)
{
  sensor_msgs::CameraInfo right = kittiInfo(true);
  right.P[3] = 0.0;
  msd_vo::StereoCamera camera;
  camera.fx = 1.0;
  const std::string why = msd_vo::stereoCameraFromInfo(kittiInfo(false), right, camera);
  EXPECT_NE(why.find("right camera_info"), std::string::npos) << why;
  EXPECT_NE(why.find("P[3]"), std::string::npos) << why;
  EXPECT_NE(why.find("baseline"), std::string::npos) << why;
  EXPECT_DOUBLE_EQ(camera.fx, 1.0) << "the output must stay untouched on failure";
}

TEST(CameraInfo, RejectsNegativeBaselineUncalibratedAndNonFinite)
{
  msd_vo::StereoCamera camera;
  sensor_msgs::CameraInfo swapped = kittiInfo(true);
  swapped.P[3] = +386.0;  // left and right swapped
  EXPECT_NE(msd_vo::stereoCameraFromInfo(kittiInfo(false), swapped, camera).find("swapped"), std::string::npos);

  sensor_msgs::CameraInfo empty;
  EXPECT_NE(msd_vo::stereoCameraFromInfo(empty, kittiInfo(true), camera).find("all zero"), std::string::npos);

  sensor_msgs::CameraInfo nan = kittiInfo(false);
  nan.P[2] = std::nan("");
  EXPECT_NE(msd_vo::stereoCameraFromInfo(nan, kittiInfo(true), camera).find("NaN"), std::string::npos);

  sensor_msgs::CameraInfo other_cx = kittiInfo(true);
  other_cx.P[2] += 3.0;
  EXPECT_NE(msd_vo::stereoCameraFromInfo(kittiInfo(false), other_cx, camera).find("cx"), std::string::npos);
}

TEST(CameraInfo, DistortionIsDetected)
{
  sensor_msgs::CameraInfo info = kittiInfo(false);
  EXPECT_FALSE(msd_vo::hasDistortion(info));
  info.D = { 0.0, 0.0, 0.0, 0.0, 0.0 };
  EXPECT_FALSE(msd_vo::hasDistortion(info));
  info.D[1] = -0.1;
  EXPECT_TRUE(msd_vo::hasDistortion(info));
}

TEST(CameraInfo, DistortionOfTheModelsLengthOrNoneIsAccepted)
{
  sensor_msgs::CameraInfo info = kittiInfo(false);  // D empty, R all zero: as common KITTI converters write it
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");
  info.distortion_model = "plumb_bob";
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");
  info.D = { -0.28, 0.07, 1e-4, -2e-4, 0.0 };
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");
  info.distortion_model = "rational_polynomial";
  info.D = { -0.28, 0.07, 1e-4, -2e-4, 0.0, 0.01, 0.0, 0.0 };
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");
  info.distortion_model = "equidistant";
  info.D = { 0.1, 0.01, 0.0, 0.0 };
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");
  info.distortion_model = "some_model_of_a_driver";  // unknown models are not checked
  info.D = { 1.0, 2.0, 3.0 };
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");
}

TEST(CameraInfo, DistortionOfTheWrongLengthIsRejectedNamingTheModel)
{
  const struct
  {
    const char* model;
    std::size_t size;
    const char* expected;
  } cases[] = { { "plumb_bob", 4, "D has 4 coefficients, but distortion_model 'plumb_bob' needs 5" },
                { "plumb_bob", 8, "D has 8 coefficients, but distortion_model 'plumb_bob' needs 5" },
                { "rational_polynomial", 5,
                  "D has 5 coefficients, but distortion_model 'rational_polynomial' needs 8" },
                { "equidistant", 5, "D has 5 coefficients, but distortion_model 'equidistant' needs 4" } };
  for (const auto& c : cases)
  {
    sensor_msgs::CameraInfo info = kittiInfo(false);
    info.distortion_model = c.model;
    info.D.assign(c.size, 0.01);
    const std::string why = msd_vo::checkRawCalibration(info);
    EXPECT_NE(why.find(c.expected), std::string::npos) << why;
  }
  sensor_msgs::CameraInfo info = kittiInfo(false);
  info.distortion_model = "plumb_bob";
  info.D = { -0.2, std::nan(""), 0.0, 0.0, 0.0 };
  EXPECT_NE(msd_vo::checkRawCalibration(info).find("D contains a NaN"), std::string::npos);
}

TEST(CameraInfo, RectificationMustBeARotationOrAllZero)
{
  sensor_msgs::CameraInfo info = kittiInfo(false);
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.7 * kPi / 180.0, Eigen::Vector3d(0.3, 1.0, -0.2).normalized())
                                       .toRotationMatrix();
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
      info.R[static_cast<std::size_t>(3 * r + c)] = rotation(r, c);
  }
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");
  // Printed with 6 decimals, as some calibration files are: still a rotation.
  for (double& v : info.R)
    v = std::round(v * 1e6) / 1e6;
  EXPECT_EQ(msd_vo::checkRawCalibration(info), "");

  sensor_msgs::CameraInfo scaled = info;
  for (double& v : scaled.R)
    v *= 1.01;
  EXPECT_NE(msd_vo::checkRawCalibration(scaled).find("R is not a rotation"), std::string::npos);

  sensor_msgs::CameraInfo mirrored = kittiInfo(false);
  mirrored.R = { -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 };  // orthonormal, det -1
  const std::string why = msd_vo::checkRawCalibration(mirrored);
  EXPECT_NE(why.find("det R = -1"), std::string::npos) << why;

  sensor_msgs::CameraInfo sheared = kittiInfo(false);
  sheared.R = { 1.0, 0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 };  // det +1, not orthonormal
  EXPECT_NE(msd_vo::checkRawCalibration(sheared).find("R is not a rotation"), std::string::npos);

  sensor_msgs::CameraInfo nan = info;
  nan.R[4] = std::nan("");
  EXPECT_NE(msd_vo::checkRawCalibration(nan).find("R is not a rotation"), std::string::npos);
}

TEST(Encodings, Mono8IsSharedWithoutCopy)
{
  sensor_msgs::ImagePtr msg = makeImage(sensor_msgs::image_encodings::MONO8, 8, 4, 1, 1);
  msg->data[5] = 77;
  cv_bridge::CvImageConstPtr grey;
  ASSERT_EQ(msd_vo::toMono8(msg, 65535.0, grey), "");
  EXPECT_EQ(grey->image.type(), CV_8UC1);
  EXPECT_EQ(grey->image.data, msg->data.data());
  EXPECT_EQ(grey->image.at<unsigned char>(0, 5), 77);
}

TEST(Encodings, ColourBecomesGrey)
{
  for (const std::string encoding : { "bgr8", "rgb8", "bgra8", "rgba8" })
  {
    const int channels = encoding.size() == 5 ? 4 : 3;
    sensor_msgs::ImagePtr msg = makeImage(encoding, 6, 3, channels, 1);
    for (std::size_t i = 0; i < msg->data.size(); ++i)
      msg->data[i] = 200;  // white-ish in every channel: grey must be 200 whatever the channel order
    cv_bridge::CvImageConstPtr grey;
    ASSERT_EQ(msd_vo::toMono8(msg, 65535.0, grey), "") << encoding;
    ASSERT_EQ(grey->image.type(), CV_8UC1) << encoding;
    EXPECT_EQ(grey->image.at<unsigned char>(1, 2), 200) << encoding;
  }
}

TEST(Encodings, Mono16IsScaledByTheWhiteLevel)
{
  sensor_msgs::ImagePtr msg = makeImage(sensor_msgs::image_encodings::MONO16, 4, 2, 1, 2);
  auto* pixels = reinterpret_cast<std::uint16_t*>(msg->data.data());
  pixels[0] = 4095;
  pixels[1] = 2048;
  pixels[2] = 65535;
  cv_bridge::CvImageConstPtr grey;
  ASSERT_EQ(msd_vo::toMono8(msg, 4095.0, grey), "");  // a 12-bit camera
  ASSERT_EQ(grey->image.type(), CV_8UC1);
  EXPECT_EQ(grey->image.at<unsigned char>(0, 0), 255);
  EXPECT_EQ(grey->image.at<unsigned char>(0, 1), 128);
  EXPECT_EQ(grey->image.at<unsigned char>(0, 2), 255) << "saturates";
  ASSERT_EQ(msd_vo::toMono8(msg, 65535.0, grey), "");
  EXPECT_EQ(grey->image.at<unsigned char>(0, 0), 16);
}

TEST(Encodings, OthersAreRejectedByName)
{
  for (const std::string encoding : { "32FC1", "bayer_rggb8", "16SC1", "yuv422" })
  {
    sensor_msgs::ImagePtr msg = makeImage(encoding, 4, 2, 1, 4);
    cv_bridge::CvImageConstPtr grey;
    const std::string why = msd_vo::toMono8(msg, 65535.0, grey);
    EXPECT_NE(why.find("'" + encoding + "'"), std::string::npos) << why;
    EXPECT_NE(why.find("mono8"), std::string::npos) << why;
  }
  sensor_msgs::ImagePtr empty = makeImage("mono8", 0, 0, 1, 1);
  cv_bridge::CvImageConstPtr grey;
  EXPECT_NE(msd_vo::toMono8(empty, 65535.0, grey).find("empty"), std::string::npos);
}

TEST(Frames, ForwardAlongCameraZIsForwardAlongBaseX)
{
  const Eigen::Isometry3d T_bc = opticalMount();
  const Eigen::Isometry3d camera_pose = makePose(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 2.0));
  const Eigen::Isometry3d base_pose = msd_vo::cameraToBase(T_bc, camera_pose);
  EXPECT_TRUE(base_pose.translation().isApprox(Eigen::Vector3d(2.0, 0.0, 0.0), 1e-12)) << base_pose.translation();
  EXPECT_TRUE(base_pose.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));

  // Turning left: a rotation about the camera's -y (up) axis is a positive yaw of base_link.
  const Eigen::Isometry3d turn = makePose(Eigen::Vector3d(0.0, -0.3, 0.0), Eigen::Vector3d::Zero());
  const Eigen::Isometry3d base_turn = msd_vo::cameraToBase(T_bc, turn);
  const Eigen::AngleAxisd yaw(base_turn.linear());
  EXPECT_NEAR(yaw.angle(), 0.3, 1e-12);
  EXPECT_TRUE(yaw.axis().isApprox(Eigen::Vector3d::UnitZ(), 1e-12)) << yaw.axis();

  const Eigen::Isometry3d back = msd_vo::baseToCamera(T_bc, base_turn);
  EXPECT_TRUE(back.isApprox(turn, 1e-12));
}

TEST(Frames, AdjointMovesAPerturbationBetweenFrames)
{
  const Eigen::Isometry3d T = makePose(Eigen::Vector3d(0.2, -0.4, 0.9), Eigen::Vector3d(1.0, -2.0, 0.5));
  Eigen::Matrix<double, 6, 1> e;
  e << 0.01, -0.02, 0.03, 0.004, 0.005, -0.006;
  const Eigen::Isometry3d lhs = T * expSE3(e) * T.inverse();
  const Eigen::Isometry3d rhs = expSE3(msd_vo::adjoint(T) * e);
  EXPECT_TRUE(lhs.matrix().isApprox(rhs.matrix(), 1e-12));
}

TEST(Frames, CovarianceToBaseWithOpticalMountPermutesAxes)
{
  Covariance6d camera = Covariance6d::Zero();
  camera.diagonal() << 1.0, 2.0, 3.0, 0.1, 0.2, 0.3;  // x right, y down, z forward
  Eigen::Isometry3d rotation_only = opticalMount();
  rotation_only.translation().setZero();
  const Covariance6d base = msd_vo::covarianceCameraToBase(rotation_only, camera);
  Eigen::Matrix<double, 6, 1> expected;
  expected << 3.0, 1.0, 2.0, 0.3, 0.1, 0.2;  // base x = camera z, base y = -camera x, base z = -camera y
  EXPECT_TRUE(base.diagonal().isApprox(expected, 1e-12)) << base.diagonal().transpose();
  EXPECT_NEAR((base - Covariance6d(base.diagonal().asDiagonal())).norm(), 0.0, 1e-12);
}

TEST(Frames, CovarianceTransportMatchesSampling)
{
  // Sampled perturbations e_c ~ N(0, C) of a camera pose, pushed through cameraToBase: their
  // right-perturbations in the base frame must have the covariance Ad C Ad^T.
  std::mt19937 rng(7);
  const Eigen::Isometry3d T_bc = opticalMount();
  const Covariance6d C = randomCovariance(rng) * 1e-2;
  const Covariance6d predicted = msd_vo::covarianceCameraToBase(T_bc, C);
  const Eigen::Isometry3d camera_pose = makePose(Eigen::Vector3d(0.0, 0.2, 0.0), Eigen::Vector3d(0.3, 0.0, 5.0));
  const Eigen::Isometry3d base_pose = msd_vo::cameraToBase(T_bc, camera_pose);
  const Eigen::LLT<Covariance6d> llt(C);
  std::normal_distribution<double> normal(0.0, 1.0);
  Covariance6d sampled = Covariance6d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i)
  {
    Eigen::Matrix<double, 6, 1> z;
    for (int k = 0; k < 6; ++k)
      z(k) = normal(rng);
    const Eigen::Matrix<double, 6, 1> e_c = llt.matrixL() * z;
    const Eigen::Isometry3d perturbed = msd_vo::cameraToBase(T_bc, camera_pose * expSE3(e_c));
    const Eigen::Isometry3d delta = base_pose.inverse() * perturbed;  // = Exp(e_b)
    Eigen::Matrix<double, 6, 1> e_b;
    const Eigen::AngleAxisd aa(delta.linear());
    e_b.head<3>() = delta.translation();  // first order is enough at these magnitudes
    e_b.tail<3>() = aa.axis() * aa.angle();
    sampled += e_b * e_b.transpose();
  }
  sampled /= n;
  EXPECT_LT((sampled - predicted).norm() / predicted.norm(), 0.05) << "sampled\n"
                                                                   << sampled << "\npredicted\n"
                                                                   << predicted;
}

TEST(Frames, TwistOfAConstantMotion)
{
  // 1 m forward and 0.1 rad of yaw in 0.1 s (base frame).
  const Eigen::Isometry3d motion = makePose(Eigen::Vector3d(0.0, 0.0, 0.1), Eigen::Vector3d::Zero()) *
                                   makePose(Eigen::Vector3d::Zero(), Eigen::Vector3d(1.0, 0.0, 0.0));
  const geometry_msgs::Twist twist = msd_vo::motionToTwist(motion, 0.1);
  EXPECT_NEAR(twist.angular.z, 1.0, 1e-9);
  EXPECT_NEAR(twist.angular.x, 0.0, 1e-12);
  // Exp of the twist over dt gives the motion back.
  Eigen::Matrix<double, 6, 1> xi;
  xi << twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y, twist.angular.z;
  EXPECT_TRUE(expSE3(xi * 0.1).matrix().isApprox(motion.matrix(), 1e-9));
  const geometry_msgs::Twist none = msd_vo::motionToTwist(motion, 0.0);
  EXPECT_EQ(none.linear.x, 0.0);
}

TEST(Odometry, MessageInBaseCoordinatesWithFiniteCovariance)
{
  const Eigen::Isometry3d T_bc = opticalMount();
  msd_vo::FrameResult result;
  result.status = msd_vo::TrackingStatus::Ok;
  result.pose = makePose(Eigen::Vector3d(0.0, -0.5 * kPi, 0.0), Eigen::Vector3d(0.0, 0.0, 3.0));  // 3 m, then left
  result.motion = makePose(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 0.8));              // 0.8 m forward
  result.pose_covariance = Covariance6d::Identity() * 1e-4;
  result.pose_covariance(2, 2) = 4e-4;  // larger along the camera's z (forward)
  result.motion_covariance = Covariance6d::Identity() * 1e-6;
  std_msgs::Header header;
  header.frame_id = "odom";
  header.stamp = ros::Time(10.0);
  const nav_msgs::Odometry odom = msd_vo::makeOdometryMsg(result, T_bc, 0.1, header, "base_link", 1e3);

  EXPECT_EQ(odom.header.frame_id, "odom");
  EXPECT_EQ(odom.child_frame_id, "base_link");
  // The camera (0.5 m ahead of and 1.2 m above base_link) went 3 m forward, then turned left
  // about its own centre: base_link swings 0.5 m to the right.
  EXPECT_NEAR(odom.pose.pose.position.x, 3.5, 1e-9);
  EXPECT_NEAR(odom.pose.pose.position.y, -0.5, 1e-9);
  EXPECT_NEAR(odom.pose.pose.position.z, 0.0, 1e-9);
  // yaw +90 deg: quaternion (0, 0, sin 45, cos 45)
  EXPECT_NEAR(odom.pose.pose.orientation.z, std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(odom.pose.pose.orientation.w, std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(odom.twist.twist.linear.x, 8.0, 1e-9);  // 0.8 m / 0.1 s along base x
  EXPECT_NEAR(odom.twist.twist.linear.y, 0.0, 1e-9);

  // Pose covariance on the odom axes: the forward (camera z) uncertainty is along odom y after
  // the 90 deg left turn (plus the lever of the 1.2 m / 0.5 m mounting on the rotation terms).
  EXPECT_GT(odom.pose.covariance[7], odom.pose.covariance[0]);
  for (double v : odom.pose.covariance)
    EXPECT_TRUE(std::isfinite(v));
  for (int i = 0; i < 6; ++i)
  {
    EXPECT_GT(odom.pose.covariance[static_cast<std::size_t>(7 * i)], 0.0);
    EXPECT_GT(odom.twist.covariance[static_cast<std::size_t>(7 * i)], 0.0);
  }
  // base x = camera z: 1e-6 m^2, plus the 1.2 m lever of the pitch variance (1.44e-6), over dt^2
  EXPECT_NEAR(odom.twist.covariance[0], 2.44e-6 / 0.01, 1e-12);
}

TEST(Odometry, FirstFrameAndNonFiniteCovariancesArePublishable)
{
  msd_vo::FrameResult first;
  first.status = msd_vo::TrackingStatus::FirstFrame;
  first.pose_covariance.setZero();
  first.motion_covariance.setZero();
  std_msgs::Header header;
  const nav_msgs::Odometry odom = msd_vo::makeOdometryMsg(first, Eigen::Isometry3d::Identity(), 0.0, header, "b", 1e3);
  for (int i = 0; i < 6; ++i)
  {
    EXPECT_DOUBLE_EQ(odom.pose.covariance[static_cast<std::size_t>(7 * i)], msd_vo::kCovarianceFloor);
    // no interval: the zero twist carries no information
    EXPECT_DOUBLE_EQ(odom.twist.covariance[static_cast<std::size_t>(7 * i)], 1e3);
  }
  EXPECT_EQ(odom.twist.twist.linear.x, 0.0);

  Covariance6d bad = Covariance6d::Identity();
  bad(3, 4) = std::numeric_limits<double>::infinity();
  boost::array<double, 36> out;
  msd_vo::toRosCovariance(bad, msd_vo::kCovarianceFloor, 1e3, out);
  EXPECT_DOUBLE_EQ(out[0], 1e3);
  EXPECT_DOUBLE_EQ(out[1], 0.0);
}

TEST(Output, PointCloudAndInfo)
{
  std_msgs::Header header;
  header.frame_id = "camera_left_optical";
  const std::vector<Eigen::Vector3d> points = { { 1.0, 2.0, 3.0 }, { -1.0, 0.5, 10.0 } };
  const sensor_msgs::PointCloud2 cloud = msd_vo::makePointCloud(points, header);
  EXPECT_EQ(cloud.header.frame_id, "camera_left_optical");
  EXPECT_EQ(cloud.width * cloud.height, 2u);
  sensor_msgs::PointCloud2ConstIterator<float> z(cloud, "z");
  EXPECT_FLOAT_EQ(*z, 3.0f);
  ++z;
  EXPECT_FLOAT_EQ(*z, 10.0f);

  msd_vo::FrameResult result;
  result.status = msd_vo::TrackingStatus::TooFewMatches;
  result.reason = "too few";
  result.counts.inliers = 42;
  result.times.window_ms = 1.75;
  result.times.total_ms = 12.5;
  const msd_vo::OdometryInfo info = msd_vo::makeInfoMsg(result, header, 1.5, 30.0);
  EXPECT_EQ(info.status, "too_few_matches");
  EXPECT_FALSE(info.ok);
  EXPECT_EQ(info.inliers, 42);
  EXPECT_DOUBLE_EQ(info.window_ms, 1.75);
  EXPECT_DOUBLE_EQ(info.total_ms, 12.5);
  EXPECT_DOUBLE_EQ(info.wrapper_ms, 1.5);
}

TEST(Conversions, InfoMessageSaysWhichMotionPredictionAndWhyNotTheImu)
{
  std_msgs::Header header;
  msd_vo::FrameResult result;
  result.status = msd_vo::TrackingStatus::Ok;
  result.prediction = msd_vo::PredictionSource::ConstantVelocity;
  result.prediction_reason = "the gyro samples stopped 0.5 s before the frame";
  result.gyro_bias = Eigen::Vector3d(0.001, -0.002, 0.003);
  msd_vo::OdometryInfo info = msd_vo::makeInfoMsg(result, header, 0.0, 0.0);
  EXPECT_EQ(info.prediction, "constant_velocity");
  EXPECT_EQ(info.prediction_reason, "the gyro samples stopped 0.5 s before the frame");
  EXPECT_DOUBLE_EQ(info.gyro_bias[0], 0.001);
  EXPECT_DOUBLE_EQ(info.gyro_bias[1], -0.002);
  EXPECT_DOUBLE_EQ(info.gyro_bias[2], 0.003);
  result.prediction = msd_vo::PredictionSource::Imu;
  result.prediction_reason.clear();
  info = msd_vo::makeInfoMsg(result, header, 0.0, 0.0);
  EXPECT_EQ(info.prediction, "imu");
  EXPECT_EQ(info.prediction_reason, "");
  EXPECT_EQ(msd_vo::makeInfoMsg(msd_vo::FrameResult(), header, 0.0, 0.0).prediction, "none");
}

TEST(Conversions, InfoMessageCarriesTheWindowTheTrackAgesTheExposureChangeAndThePointShare)
{
  std_msgs::Header header;
  msd_vo::FrameResult result;
  result.status = msd_vo::TrackingStatus::Ok;
  result.window_status = msd_vo::WindowStatus::TooLargeCorrection;
  result.window_reason = "the refinement moved the newest keyframe by 0.7 m";
  result.window_keyframes = 8;
  result.window_points = 412;
  result.window_iterations = 6;
  result.window_rejected_tracks = 4;
  result.window_rejected_observations = 9;
  result.track_age_mean = 3.25;
  result.track_age_median = 3.0;
  result.rejoined_tracks = 17;
  result.exposure_change = 1.3;
  result.point_share = 0.9992;
  const msd_vo::OdometryInfo info = msd_vo::makeInfoMsg(result, header, 0.0, 0.0);
  EXPECT_EQ(info.window_status, "too_large_correction");
  EXPECT_EQ(info.window_reason, "the refinement moved the newest keyframe by 0.7 m");
  EXPECT_EQ(info.window_keyframes, 8);
  EXPECT_EQ(info.window_points, 412);
  EXPECT_EQ(info.window_iterations, 6);
  EXPECT_EQ(info.window_rejected_tracks, 4);
  EXPECT_EQ(info.window_rejected_observations, 9);
  EXPECT_DOUBLE_EQ(info.track_age_mean, 3.25);
  EXPECT_DOUBLE_EQ(info.track_age_median, 3.0);
  EXPECT_EQ(info.rejoined_tracks, 17);
  EXPECT_DOUBLE_EQ(info.exposure_change, 1.3);
  EXPECT_DOUBLE_EQ(info.point_share, 0.9992);
  EXPECT_EQ(msd_vo::makeInfoMsg(msd_vo::FrameResult(), header, 0.0, 0.0).window_status, "off");
  EXPECT_EQ(msd_vo::makeInfoMsg(msd_vo::FrameResult(), header, 0.0, 0.0).exposure_change, 1.0);
  EXPECT_EQ(msd_vo::makeInfoMsg(msd_vo::FrameResult(), header, 0.0, 0.0).point_share, 0.0);
}


TEST(RosWrapperParams, DefaultsAreValid)
{
  EXPECT_EQ(msd_vo::RosWrapperParams().validate(), "");
}

TEST(RosWrapperParams, EveryOutOfRangeValueIsRejectedNamingIt)
{
  using Change = std::function<void(msd_vo::RosWrapperParams&)>;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<std::string, Change>> cases = {
    { "odom_frame_id", [](msd_vo::RosWrapperParams& p) { p.odom_frame_id = ""; } },
    { "base_frame_id", [](msd_vo::RosWrapperParams& p) { p.base_frame_id = ""; } },
    { "base_frame_id", [](msd_vo::RosWrapperParams& p) { p.base_frame_id = p.odom_frame_id; } },
    { "queue_size", [](msd_vo::RosWrapperParams& p) { p.queue_size = 0; } },
    { "queue_size", [](msd_vo::RosWrapperParams& p) { p.queue_size = 101; } },
    { "path_max_length", [](msd_vo::RosWrapperParams& p) { p.path_max_length = -1; } },
    { "tf_timeout", [](msd_vo::RosWrapperParams& p) { p.tf_timeout = -0.1; } },
    { "tf_timeout", [nan](msd_vo::RosWrapperParams& p) { p.tf_timeout = nan; } },
    { "mono16_max", [](msd_vo::RosWrapperParams& p) { p.mono16_max = 0.5; } },
    { "mono16_max", [](msd_vo::RosWrapperParams& p) { p.mono16_max = 65536.0; } },
    { "sync_check_period", [](msd_vo::RosWrapperParams& p) { p.sync_check_period = 0.0; } },
    { "sync_check_period", [nan](msd_vo::RosWrapperParams& p) { p.sync_check_period = nan; } },
  };
  for (const auto& [name, change] : cases)
  {
    msd_vo::RosWrapperParams params;
    change(params);
    const std::string why = params.validate();
    EXPECT_EQ(why.rfind(name + " = ", 0), 0u) << "for " << name << ": '" << why << "'";
    EXPECT_NE(why.find("must"), std::string::npos) << why;
  }
}

}  // namespace

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
