// The raw cameras of the synthetic sequence (make_synthetic_sequence --raw): their calibration,
// that OpenCV's rectification (what image_proc runs) turns their images back into the rectified
// view, the camera_info YAML files, and the raw sequence folder.

#include "msd_vo/dataset/camera_info_file.h"
#include "msd_vo/dataset/kitti_sequence.h"
#include "msd_vo/dataset/raw_stereo_rig.h"
#include "msd_vo/dataset/synthetic_sequence.h"

#include "temporary_folder.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

namespace msd_vo
{
namespace
{

constexpr double kPi = 3.14159265358979323846;

/// The camera of make_synthetic_sequence at another image size: a centred crop of the KITTI camera.
StereoCamera croppedKittiCamera(cv::Size size)
{
  StereoCamera camera = SyntheticSequenceOptions::kittiCamera();
  camera.cx += 0.5 * (size.width - 1241);
  camera.cy += 0.5 * (size.height - 376);
  return camera;
}

cv::Mat rectifyLikeImageProc(const cv::Mat& raw, const CameraInfoCalibration& c)
{
  // image_geometry::PinholeCameraModel::rectifyImage: initUndistortRectifyMap(K, D, R, P) into
  // fixed-point maps, then remap.
  cv::Mat map1, map2, rectified;
  cv::initUndistortRectifyMap(cv::Matx33d(c.K.data()), c.D, cv::Matx33d(c.R.data()),
                              cv::Matx34d(c.P.data()), raw.size(), CV_16SC2, map1, map2);
  cv::remap(raw, rectified, map1, map2, cv::INTER_LINEAR);
  return rectified;
}

/// Sub-pixel shift of @p b against @p a in a window [px].
double windowShift(const cv::Mat& a, const cv::Mat& b, const cv::Rect& window)
{
  cv::Mat fa, fb;
  a(window).convertTo(fa, CV_64F);
  b(window).convertTo(fb, CV_64F);
  const cv::Point2d shift = cv::phaseCorrelate(fa, fb);
  return std::hypot(shift.x, shift.y);
}

TEST(RawStereoRig, IsAWideAngleLensWithASmallRotationInFrontOfTheRectifiedPair)
{
  const cv::Size size(640, 240);
  const StereoCamera camera = croppedKittiCamera(size);
  const RawStereoRig rig(camera, size);
  for (int i = 0; i < 2; ++i)
  {
    SCOPED_TRACE("camera " + std::to_string(i));
    const CameraInfoCalibration& c = rig.calibration(i);
    EXPECT_EQ(c.camera_name, "image_" + std::to_string(i));
    EXPECT_EQ(c.width, 640);
    EXPECT_EQ(c.height, 240);
    EXPECT_EQ(c.distortion_model, "plumb_bob");
    ASSERT_EQ(c.D.size(), 5u);
    EXPECT_LE(c.D[0], -0.25);
    EXPECT_GE(c.D[0], -0.3);
    EXPECT_GT(c.D[1], 0.0);
    EXPECT_LT(std::abs(c.D[2]) + std::abs(c.D[3]), 2e-3);
    const cv::Matx33d R(c.R.data());
    cv::Vec3d rotation_vector;
    cv::Rodrigues(R, rotation_vector);
    const double degrees = cv::norm(rotation_vector) * 180.0 / kPi;
    EXPECT_GE(degrees, 0.5);
    EXPECT_LE(degrees, 1.0);
    EXPECT_LT(cv::norm(R.t() * R - cv::Matx33d::eye(), cv::NORM_INF), 1e-12);
    // P is the rectified pair's, the right one with Tx = -fx * baseline.
    EXPECT_EQ(c.P[0], camera.fx);
    EXPECT_EQ(c.P[2], camera.cx);
    EXPECT_EQ(c.P[5], camera.fy);
    EXPECT_EQ(c.P[6], camera.cy);
    EXPECT_DOUBLE_EQ(c.P[3], i == 0 ? 0.0 : -camera.fx * camera.baseline);
    EXPECT_NEAR(c.K[0], 0.9 * camera.fx, 1e-9);
  }
  EXPECT_NE(rig.calibration(0).D, rig.calibration(1).D) << "two lenses, two calibrations";
}

TEST(RawStereoRig, RawAndRectifiedImagesAreCoveredWithoutBorders)
{
  for (const cv::Size size : { cv::Size(640, 240), cv::Size(1241, 376) })
  {
    SCOPED_TRACE(std::to_string(size.width) + "x" + std::to_string(size.height));
    const RawStereoRig rig(croppedKittiCamera(size), size);
    for (int i = 0; i < 2; ++i)
    {
      EXPECT_EQ(rig.rawCoverage(i), 1.0) << "raw pixels beyond the rendered view stay black";
      EXPECT_EQ(rig.rectifiedCoverage(i), 1.0) << "image_proc's rectified image would have a black border";
      EXPECT_GT(rig.renderSize(i).width, size.width) << "the raw camera sees wider";
      EXPECT_LE(rig.renderSize(i).width, 3 * size.width);
    }
  }
}

TEST(RawStereoRig, RawPixelsAreWhereImageProcLooksForThem)
{
  // Render "images" whose value is the rendered view's own x (y) coordinate, make the raw images of
  // them with the rig, and rectify those as image_proc does: every rectified pixel must find its
  // own coordinates again, i.e. the rig's raw <- rectified resampling is the inverse of image_proc's.
  const cv::Size size(640, 240);
  const StereoCamera camera = croppedKittiCamera(size);
  const RawStereoRig rig(camera, size);
  for (int i = 0; i < 2; ++i)
  {
    const cv::Size view = rig.renderSize(i);
    cv::Mat view_x(view, CV_32FC1), view_y(view, CV_32FC1);
    for (int v = 0; v < view.height; ++v)
    {
      for (int u = 0; u < view.width; ++u)
      {
        view_x.at<float>(v, u) = static_cast<float>(u);
        view_y.at<float>(v, u) = static_cast<float>(v);
      }
    }
    // The view's pixel (0, 0) is rectified pixel (x0, y0).
    const double x0 = camera.cx - rig.renderCamera(i).cx;
    const double y0 = camera.cy - rig.renderCamera(i).cy;
    // Bilinear both ways: it reproduces the linear ramps exactly (bicubic does not, see rawFromRendered).
    const cv::Mat back_x =
        rectifyLikeImageProc(rig.rawFromRendered(view_x, i, cv::INTER_LINEAR), rig.calibration(i));
    const cv::Mat back_y =
        rectifyLikeImageProc(rig.rawFromRendered(view_y, i, cv::INTER_LINEAR), rig.calibration(i));
    double largest = 0.0;
    for (int v = 2; v < size.height - 2; ++v)
    {
      for (int u = 2; u < size.width - 2; ++u)
      {
        largest = std::max(largest, std::hypot(back_x.at<float>(v, u) + x0 - u, back_y.at<float>(v, u) + y0 - v));
      }
    }
    // cv::remap with either map samples at 1/32 px (fixed point): twice, at most 1/32 px per axis.
    EXPECT_LT(largest, 0.06) << "camera " << i << ": rectified pixel -> raw -> rectified [px]";
    std::printf("camera %d: rectified -> raw -> rectified within %.4f px\n", i, largest);
  }
}

TEST(RawStereoRig, ImageProcsRectificationGivesTheRectifiedViewBack)
{
  SyntheticSequenceOptions options;
  options.width = 640;
  options.height = 240;
  options.camera = croppedKittiCamera(cv::Size(options.width, options.height));
  options.frames = 30;
  options.photometric.enabled = false;
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  const SyntheticWorld world = makeSyntheticWorld(options, trajectory);
  const RawStereoRig rig(options.camera, cv::Size(options.width, options.height));
  cv::Mat rectified_left, rectified_right, raw_left, raw_right;
  renderSyntheticFrame(world, options, trajectory, 20, rectified_left, rectified_right);
  renderRawSyntheticFrame(world, options, trajectory, rig, 20, raw_left, raw_right);
  ASSERT_EQ(raw_left.size(), rectified_left.size());
  ASSERT_EQ(raw_left.type(), CV_8UC1);

  const cv::Mat rectified[2] = { rectified_left, rectified_right };
  const cv::Mat raw[2] = { raw_left, raw_right };
  // The four corners, where the lens moves the scene most, and the centre.
  const cv::Rect windows[] = { { 8, 8, 128, 96 }, { 504, 8, 128, 96 }, { 8, 136, 128, 96 }, { 504, 136, 128, 96 },
                               { 256, 72, 128, 96 } };
  for (int i = 0; i < 2; ++i)
  {
    SCOPED_TRACE("camera " + std::to_string(i));
    const cv::Mat back = rectifyLikeImageProc(raw[i], rig.calibration(i));
    double largest_back = 0.0;
    double smallest_raw = 1e9;
    for (const cv::Rect& window : windows)
    {
      largest_back = std::max(largest_back, windowShift(rectified[i], back, window));
      smallest_raw = std::min(smallest_raw, windowShift(rectified[i], raw[i], window));
    }
    // phaseCorrelate itself is off by up to 0.1 px between an image and a blurred copy of it.
    EXPECT_LT(largest_back, 0.15) << "the rectified raw image is displaced from the rectified view [px]";
    // ... while the raw image itself is not the rectified view (the centre moves least).
    EXPECT_GT(smallest_raw, 1.0) << "the raw image looks rectified [px]";
    cv::Mat difference;
    cv::absdiff(rectified[i], back, difference);
    EXPECT_LT(cv::mean(difference)[0], 4.0) << "mean grey difference after resampling twice";
    std::printf("camera %d: rectified raw image displaced by at most %.3f px, raw image by at least %.2f px, "
                "mean difference %.2f grey levels; rendered view %dx%d\n",
                i, largest_back, smallest_raw, cv::mean(difference)[0], rig.renderSize(i).width,
                rig.renderSize(i).height);
  }
}

TEST(RawCameraParams, ValidateNamesTheBadValue)
{
  RawCameraParams params;
  EXPECT_EQ(params.validate(), "");
  params.focal_scale = 1.2;
  EXPECT_NE(params.validate().find("focal_scale"), std::string::npos);
  params = RawCameraParams();
  params.distortion[1][1] = 0.01;  // with k1 = -0.27: the model folds over
  EXPECT_NE(params.validate().find("folds over"), std::string::npos) << params.validate();
  params = RawCameraParams();
  params.rotation_deg[0][2] = std::nan("");
  EXPECT_NE(params.validate().find("finite"), std::string::npos);
  EXPECT_THROW(RawStereoRig(croppedKittiCamera(cv::Size(640, 240)), cv::Size(640, 240), params),
               std::invalid_argument);
}

TEST(CameraInfoFile, RoundTripKeepsEveryValue)
{
  test::TemporaryFolder folder;
  const RawStereoRig rig(croppedKittiCamera(cv::Size(640, 240)), cv::Size(640, 240));
  const CameraInfoCalibration& written = rig.calibration(1);
  writeCameraInfoFile(folder / "right.yaml", written);
  const CameraInfoCalibration read = readCameraInfoFile(folder / "right.yaml");
  EXPECT_EQ(read.camera_name, "image_1");
  EXPECT_EQ(read.width, 640);
  EXPECT_EQ(read.height, 240);
  EXPECT_EQ(read.distortion_model, "plumb_bob");
  ASSERT_EQ(read.D.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i)
    EXPECT_NEAR(read.D[i], written.D[i], 1e-12 * std::abs(written.D[i]));
  for (std::size_t i = 0; i < 9; ++i)
  {
    EXPECT_NEAR(read.K[i], written.K[i], 1e-12 * std::abs(written.K[i]));
    EXPECT_NEAR(read.R[i], written.R[i], 1e-12);
  }
  for (std::size_t i = 0; i < 12; ++i)
    EXPECT_NEAR(read.P[i], written.P[i], 1e-12 * std::abs(written.P[i]));

  // The layout of ROS camera calibration files.
  std::ifstream in(folder / "right.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* line : { "image_width: 640\n", "image_height: 240\n", "camera_name: image_1\n",
                            "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [", "distortion_model: plumb_bob\n",
                            "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [",
                            "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [",
                            "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [" })
  {
    EXPECT_NE(text.find(line), std::string::npos) << "no '" << line << "' in\n" << text;
  }
}

TEST(CameraInfoFile, BadFilesAreRejectedNamingTheField)
{
  test::TemporaryFolder folder;
  const std::string good = "image_width: 64\nimage_height: 32\ncamera_name: c\n"
                           "camera_matrix: {rows: 3, cols: 3, data: [50, 0, 31.5, 0, 50, 15.5, 0, 0, 1]}\n"
                           "distortion_model: plumb_bob\n"
                           "distortion_coefficients: {rows: 1, cols: 5, data: [-0.2, 0.05, 0, 0, 0]}\n"
                           "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
                           "projection_matrix: {rows: 3, cols: 4,\n"
                           "                    data: [50, 0, 31.5, 0, 0, 50, 15.5, 0, 0, 0, 1, 0]}\n";
  EXPECT_EQ(readCameraInfoFile(folder.write("good.yaml", good)).K[2], 31.5);
  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  const struct
  {
    std::string text;
    const char* expected;
  } cases[] = {
    { replaced("image_height: 32\n", ""), "image_height is missing" },
    { replaced("image_width: 64", "image_width: -64"), "image_width must be a positive whole number" },
    { replaced("[50, 0, 31.5, 0, 50, 15.5, 0, 0, 1]", "[50, 0, 31.5, 0, 50, 15.5, 0, 0]"),
      "camera_matrix holds 8 values, but rows x cols = 9" },
    { replaced("rows: 3, cols: 4", "rows: 4, cols: 3"), "projection_matrix must be 3 x 4, got 4 x 3" },
    { replaced("[-0.2, 0.05, 0, 0, 0]}", "[-0.2, 0.05, 0, 0]}"), "distortion_coefficients holds 4 values, but" },
    { replaced("cols: 5, data: [-0.2, 0.05, 0, 0, 0]", "cols: 4, data: [-0.2, 0.05, 0, 0]"),
      "distortion_coefficients holds 4 values, but distortion_model plumb_bob needs 5" },
    { replaced("15.5, 0, 0, 1]", "15.5, 0, 0, x]"), "camera_matrix value 8 is not a finite number" },
    { replaced("[1, 0, 0, 0, 1", "[nan, 0, 0, 0, 1"), "rectification_matrix value 0 is not a finite number" },
    { "image_width: [", "is not valid YAML" },
  };
  for (const auto& c : cases)
  {
    const std::string path = folder.write("bad.yaml", c.text);
    try
    {
      readCameraInfoFile(path);
      ADD_FAILURE() << "accepted:\n" << c.text;
    }
    catch (const std::runtime_error& e)
    {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << "the file is not named: " << e.what();
    }
  }
  EXPECT_THROW(readCameraInfoFile(folder / "missing.yaml"), std::runtime_error);
  EXPECT_THROW(readCameraInfoFile(folder.path()), std::runtime_error);
}

TEST(SyntheticSequence, RawFolderHasTheRawImagesTheirCalibrationAndTheSameGroundTruth)
{
  test::TemporaryFolder rectified_folder;
  test::TemporaryFolder raw_folder;
  SyntheticSequenceOptions options;
  options.frames = 4;
  options.width = 320;
  options.height = 160;
  options.camera = croppedKittiCamera(cv::Size(options.width, options.height));
  options.render.threads = 1;
  writeSyntheticSequence(rectified_folder.path(), options);
  options.raw = true;
  writeSyntheticSequence(raw_folder.path(), options);
  EXPECT_EQ(raw_folder.entries(), 7u) << "image_0, image_1, calib.txt, times.txt, poses.txt, camera_info_0.yaml, "
                                         "camera_info_1.yaml";
  EXPECT_EQ(rectified_folder.entries(), 5u) << "no calibration files without raw";
  const auto contents = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  for (const char* name : { "calib.txt", "times.txt", "poses.txt" })
  {
    EXPECT_EQ(contents(raw_folder / name), contents(rectified_folder / name)) << name << " differs";
  }

  const RawStereoRig rig(options.camera, cv::Size(options.width, options.height));
  const KittiSequence raw(raw_folder.path());
  const KittiSequence rectified(rectified_folder.path());
  ASSERT_EQ(raw.size(), 4u);
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  cv::Mat left, right, raw_left, raw_right, expected_left, expected_right;
  raw.readFrame(2, raw_left, raw_right);
  rectified.readFrame(2, left, right);
  renderRawSyntheticFrame(makeSyntheticWorld(options, trajectory), options, trajectory, rig, 2, expected_left,
                          expected_right);
  EXPECT_EQ(cv::norm(raw_left, expected_left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(raw_right, expected_right, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(raw_left, left, cv::NORM_L1) / static_cast<double>(left.total()), 5.0)
      << "the raw images are the rectified ones";
  for (int i = 0; i < 2; ++i)
  {
    const CameraInfoCalibration file = readCameraInfoFile(raw_folder / cameraInfoFileName(i));
    EXPECT_EQ(file.D.size(), 5u);
    EXPECT_NEAR(file.D[0], rig.calibration(i).D[0], 1e-12);
    EXPECT_NEAR(file.P[3], rig.calibration(i).P[3], 1e-9);
  }

  // --force without raw over a raw folder: it is no raw folder any more.
  options.raw = false;
  writeSyntheticSequence(raw_folder.path(), options, true);
  EXPECT_FALSE(std::filesystem::exists(raw_folder / cameraInfoFileName(0)));
  EXPECT_FALSE(std::filesystem::exists(raw_folder / cameraInfoFileName(1)));
}

}  // namespace
}  // namespace msd_vo
