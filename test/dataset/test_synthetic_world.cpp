#include "msd_vo/dataset/synthetic_sequence.h"
#include "msd_vo/dataset/synthetic_world.h"
#include "scene_geometry.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

namespace msd_vo
{
namespace
{

SurfaceTexture flatTexture(double grey)
{
  SurfaceTexture texture;
  texture.grey = grey;
  texture.shaded = false;
  return texture;
}

Eigen::Isometry3d tiltedPose()
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Eigen::AngleAxisd yaw(0.14, Eigen::Vector3d::UnitY());
  const Eigen::AngleAxisd pitch(-0.09, Eigen::Vector3d::UnitX());
  const Eigen::AngleAxisd roll(0.05, Eigen::Vector3d::UnitZ());
  pose.linear() = (yaw * pitch * roll).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.3, -0.2, 0.1);
  return pose;
}

/// Area [px^2] and centroid [px] of an image read as coverage (grey / full).
void coverageMoments(const cv::Mat& image, double full, double& area, Eigen::Vector2d& centroid)
{
  double sum = 0.0;
  double su = 0.0;
  double sv = 0.0;
  for (int v = 0; v < image.rows; ++v)
  {
    for (int u = 0; u < image.cols; ++u)
    {
      const double c = image.at<float>(v, u) / full;
      sum += c;
      su += c * u;
      sv += c * v;
    }
  }
  area = sum;
  centroid = Eigen::Vector2d(su / sum, sv / sum);
}

/// Area and centroid of the convex hull of the projected box corners (the exact silhouette).
void silhouetteMoments(const std::vector<Eigen::Vector2d>& projected, double& area, Eigen::Vector2d& centroid)
{
  std::vector<cv::Point2f> points;
  for (const Eigen::Vector2d& p : projected)
  {
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  const cv::Moments m = cv::moments(hull);
  area = m.m00;
  centroid = Eigen::Vector2d(m.m10 / m.m00, m.m01 / m.m00);
}

// The renderer against the pinhole model, to a small fraction of a pixel: a
// flat white box on black, seen by a tilted camera; the rendered coverage must
// have the area and the centroid of the projected silhouette. A half-pixel
// offset, a transposed rotation or a wrong baseline sign fails this by > 0.4 px.
TEST(SyntheticWorld, SilhouetteMatchesThePinholeProjection)
{
  SyntheticWorld world;
  world.setSky(0.0, 0.0, 0.0);
  RenderParams params;
  params.fog_distance = 0.0;
  params.edge_samples = 4;
  params.threads = 2;
  world.setRenderParams(params);
  StereoCamera camera;
  camera.fx = 180.0;
  camera.fy = 175.0;
  camera.cx = 99.3;
  camera.cy = 74.6;
  camera.baseline = 0.5;
  const Eigen::Isometry3d T_world_left = tiltedPose();
  const Eigen::Vector3d centre = T_world_left * Eigen::Vector3d(0.4, 0.2, 8.0);
  const Eigen::Vector3d half(1.0, 0.6, 0.8);
  world.addBox(centre - half, centre + half, flatTexture(200.0));

  const cv::Size size(200, 150);
  const Eigen::Isometry3d T_world_right = T_world_left * Eigen::Translation3d(camera.baseline, 0.0, 0.0);
  const cv::Mat left = world.renderView(camera, T_world_left, size);
  const cv::Mat right = world.renderView(camera, T_world_right, size);
  std::vector<Eigen::Vector2d> left_corners;
  std::vector<Eigen::Vector2d> right_corners;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3d sign((c & 1) ? 1.0 : -1.0, (c & 2) ? 1.0 : -1.0, (c & 4) ? 1.0 : -1.0);
    const Eigen::Vector3d corner = centre + sign.cwiseProduct(half);
    const Eigen::Vector3d in_left = T_world_left.inverse() * corner;
    left_corners.push_back(camera.projectLeft(in_left));
    right_corners.push_back(camera.projectRight(in_left));
  }
  double expected_area = 0.0;
  double rendered_area = 0.0;
  Eigen::Vector2d expected_centroid;
  Eigen::Vector2d rendered_centroid;
  silhouetteMoments(left_corners, expected_area, expected_centroid);
  coverageMoments(left, 200.0, rendered_area, rendered_centroid);
  EXPECT_GT(expected_area, 1000.0);
  EXPECT_NEAR(rendered_area, expected_area, 0.003 * expected_area);
  EXPECT_NEAR(rendered_centroid.x(), expected_centroid.x(), 0.03);
  EXPECT_NEAR(rendered_centroid.y(), expected_centroid.y(), 0.03);

  silhouetteMoments(right_corners, expected_area, expected_centroid);
  coverageMoments(right, 200.0, rendered_area, rendered_centroid);
  EXPECT_NEAR(rendered_area, expected_area, 0.003 * expected_area);
  EXPECT_NEAR(rendered_centroid.x(), expected_centroid.x(), 0.03);
  EXPECT_NEAR(rendered_centroid.y(), expected_centroid.y(), 0.03);

  cv::Mat left8;
  cv::Mat right8;
  world.render(camera, T_world_left, size, left8, right8);
  EXPECT_EQ(left8.type(), CV_8UC1);
  cv::Mat rounded;
  right.convertTo(rounded, CV_8U);
  EXPECT_EQ(cv::norm(rounded, right8, cv::NORM_INF), 0.0) << "render() must use the right camera at +baseline";
}

TEST(SyntheticWorld, IntersectFindsTheNearestSurface)
{
  SyntheticWorld world;
  EXPECT_FALSE(world.intersect(Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitZ()).has_value()) << "no ground yet";
  world.setGround(flatTexture(100.0));
  const int box = world.addBox(Eigen::Vector3d(4.0, -1.0, 0.0), Eigen::Vector3d(6.0, 1.0, 3.0), flatTexture(50.0));
  const int pole = world.addCylinder(Eigen::Vector2d(2.0, 0.0), 0.5, 0.0, 1.0, flatTexture(50.0));
  EXPECT_EQ(world.primitiveCount(), 2u);

  const auto hit_box = world.intersect(Eigen::Vector3d(0.0, 0.0, 2.0), Eigen::Vector3d(3.0, 0.0, 0.0));
  ASSERT_TRUE(hit_box.has_value());
  EXPECT_EQ(hit_box->primitive, box);
  EXPECT_NEAR(hit_box->distance, 4.0, 1e-12);
  EXPECT_TRUE(hit_box->normal.isApprox(-Eigen::Vector3d::UnitX()));

  const auto hit_pole = world.intersect(Eigen::Vector3d(0.0, 0.0, 0.5), Eigen::Vector3d(1.0, 0.0, 0.0));
  ASSERT_TRUE(hit_pole.has_value());
  EXPECT_EQ(hit_pole->primitive, pole);
  EXPECT_NEAR(hit_pole->distance, 1.5, 1e-12);
  EXPECT_TRUE(hit_pole->normal.isApprox(-Eigen::Vector3d::UnitX()));

  const auto hit_top = world.intersect(Eigen::Vector3d(2.0, 0.0, 5.0), Eigen::Vector3d(0.0, 0.0, -1.0));
  ASSERT_TRUE(hit_top.has_value());
  EXPECT_EQ(hit_top->primitive, pole);
  EXPECT_NEAR(hit_top->distance, 4.0, 1e-12);
  EXPECT_TRUE(hit_top->normal.isApprox(Eigen::Vector3d::UnitZ()));

  const auto hit_ground = world.intersect(Eigen::Vector3d(0.0, 3.0, 2.0), Eigen::Vector3d(1.0, 0.0, -1.0));
  ASSERT_TRUE(hit_ground.has_value());
  EXPECT_EQ(hit_ground->primitive, SyntheticWorld::kGround);
  EXPECT_TRUE(hit_ground->point.isApprox(Eigen::Vector3d(2.0, 3.0, 0.0)));

  EXPECT_FALSE(world.intersect(Eigen::Vector3d(0.0, 0.0, 2.0), Eigen::Vector3d(-1.0, 0.0, 0.2)).has_value());
  EXPECT_NEAR(world.clearance(Eigen::Vector2d(0.0, 0.0)), 1.5, 1e-12);
  EXPECT_NEAR(world.clearance(Eigen::Vector2d(5.0, 4.0)), 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(world.clearance(Eigen::Vector2d(5.0, 0.0)), 0.0);
}

double bilinear(const cv::Mat& image, double x, double y)
{
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const double ax = x - x0;
  const double ay = y - y0;
  const auto at = [&](int yy, int xx) { return static_cast<double>(image.at<float>(yy, xx)); };
  const double top = (1 - ax) * at(y0, x0) + ax * at(y0, x0 + 1);
  const double bottom = (1 - ax) * at(y0 + 1, x0) + ax * at(y0 + 1, x0 + 1);
  return (1 - ay) * top + ay * bottom;
}

/// A rendered view and its camera pose.
struct View
{
  cv::Mat image;              // CV_32FC1
  Eigen::Isometry3d T_world;  // camera in the world
};

/**
 * Residual shift [px] of view b against view a around pixel (u, v) of a. Each
 * pixel of a 7x7 patch of a is cast into the scene and projected into b, so
 * the exact perspective warp is applied; the shift then added to all
 * projections that minimises the intensity differences is what the renderer
 * gets wrong. False when the patch spans two surfaces, is occluded in b or
 * leaves b.
 */
bool residualShift(const SyntheticWorld& world, const StereoCamera& camera, const View& a, const View& b, int u, int v,
                   Eigen::Vector2d& shift)
{
  constexpr int kRadius = 3;
  std::vector<Eigen::Vector2d> targets;
  std::vector<double> values;
  std::optional<SyntheticWorld::Hit> first;
  for (int j = -kRadius; j <= kRadius; ++j)
  {
    for (int i = -kRadius; i <= kRadius; ++i)
    {
      const auto hit = test::castThroughPixel(world, camera, a.T_world, u + i, v + j);
      if (!hit)
      {
        return false;
      }
      if (!first)
      {
        first = hit;
      }
      else if (!test::sameSurface(*hit, *first))
      {
        return false;
      }
      const Eigen::Vector3d in_b = b.T_world.inverse() * hit->point;
      if (in_b.z() < 1.0)
      {
        return false;
      }
      const Eigen::Vector2d q = camera.projectLeft(in_b);
      if (q.x() < 3 || q.y() < 3 || q.x() > b.image.cols - 4 || q.y() > b.image.rows - 4)
      {
        return false;
      }
      if (!test::seenFrom(world, b.T_world.translation(), hit->point))
      {
        return false;  // occluded in b
      }
      targets.push_back(q);
      values.push_back(a.image.at<float>(v + j, u + i));
    }
  }
  constexpr int kSteps = 10;  // +-1 px in steps of 0.1 px
  const auto cost = [&](double dx, double dy) {
    double sum = 0.0;
    for (std::size_t k = 0; k < targets.size(); ++k)
    {
      const double d = bilinear(b.image, targets[k].x() + dx, targets[k].y() + dy) - values[k];
      sum += d * d;
    }
    return sum;
  };
  double best = std::numeric_limits<double>::infinity();
  int best_i = 0;
  int best_j = 0;
  for (int j = -kSteps; j <= kSteps; ++j)
  {
    for (int i = -kSteps; i <= kSteps; ++i)
    {
      const double c = cost(0.1 * i, 0.1 * j);
      if (c < best)
      {
        best = c;
        best_i = i;
        best_j = j;
      }
    }
  }
  const auto refine = [&](double x, double y, double dx, double dy) {
    const double before = cost(x - dx, y - dy);
    const double after = cost(x + dx, y + dy);
    const double curvature = before - 2.0 * best + after;
    return curvature > 0.0 ? std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5) : 0.0;
  };
  const double x = 0.1 * best_i;
  const double y = 0.1 * best_j;
  shift = Eigen::Vector2d(x + 0.1 * refine(x, y, 0.1, 0.0), y + 0.1 * refine(x, y, 0.0, 0.1));
  return true;
}

double percentile(std::vector<double> values, double fraction)
{
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(fraction * (values.size() - 1))];
}

// The street renders consistently with the ground-truth poses: the texture
// seen around a left pixel reappears where the pinhole model, fed with the
// scene geometry and the poses, puts it in the right image and in the left
// image two frames later, to a small fraction of a pixel. (A half-pixel
// offset shifts every view alike and hides here: the silhouette test above
// catches that one.)
TEST(SyntheticWorld, StreetViewsAgreeWithGroundTruthToSubPixel)
{
  SyntheticSequenceOptions options;
  options.frames = 40;
  options.cropImages(640, 200);
  options.photometric.enabled = false;
  options.render.threads = 2;
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  const SyntheticWorld world = makeSyntheticWorld(options, trajectory);
  const cv::Size size(options.width, options.height);
  // The images as the sequence writer makes them (rounded to 8 bits), the poses as in poses.txt.
  cv::Mat images[4];
  renderSyntheticFrame(world, options, trajectory, 10, images[0], images[1]);
  renderSyntheticFrame(world, options, trajectory, 12, images[2], images[3]);
  View left;
  left.T_world = trajectory.T_world_left[10];
  images[0].convertTo(left.image, CV_32F);
  View right;
  right.T_world = left.T_world * Eigen::Translation3d(options.camera.baseline, 0.0, 0.0);
  images[1].convertTo(right.image, CV_32F);
  View later;
  later.T_world = trajectory.T_world_left[0] * trajectory.groundTruth()[12];
  images[2].convertTo(later.image, CV_32F);

  // Corner-like points only (large smallest eigenvalue of the structure
  // tensor): along a straight edge a patch cannot be located at all.
  cv::Mat corner_strength;
  cv::cornerMinEigenVal(left.image, corner_strength, 7, 3);
  std::vector<float> strengths(corner_strength.begin<float>(), corner_strength.end<float>());
  std::nth_element(strengths.begin(), strengths.begin() + strengths.size() * 9 / 10, strengths.end());
  const float strong = strengths[strengths.size() * 9 / 10];

  SeededRandom random(5);
  std::vector<double> stereo_du, stereo_dv, temporal_du, temporal_dv;
  int tried = 0;
  while (stereo_du.size() < 50 && tried < 20000)
  {
    ++tried;
    const int u = static_cast<int>(random.uniform(10.0, size.width - 10.0));
    const int v = static_cast<int>(random.uniform(10.0, size.height - 10.0));
    if (corner_strength.at<float>(v, u) < strong)
    {
      continue;
    }
    const auto hit = test::castThroughPixel(world, options.camera, left.T_world, u, v);
    if (!hit)
    {
      continue;
    }
    const Eigen::Vector3d in_left = left.T_world.inverse() * hit->point;
    const Eigen::Vector2d core_right = options.camera.projectRight(in_left);
    const Eigen::Vector2d in_right = options.camera.projectLeft(right.T_world.inverse() * hit->point);
    ASSERT_NEAR(core_right.x(), in_right.x(), 1e-6) << "the right camera is the core's StereoCamera right camera";
    ASSERT_NEAR(core_right.y(), v, 1e-6) << "rectified: a point has the same row in both images";
    Eigen::Vector2d stereo;
    Eigen::Vector2d temporal;
    if (!residualShift(world, options.camera, left, right, u, v, stereo) ||
        !residualShift(world, options.camera, left, later, u, v, temporal))
    {
      continue;
    }
    stereo_du.push_back(std::abs(stereo.x()));
    stereo_dv.push_back(std::abs(stereo.y()));
    temporal_du.push_back(std::abs(temporal.x()));
    temporal_dv.push_back(std::abs(temporal.y()));
  }
  ASSERT_GE(stereo_du.size(), 40u) << "too few textured, visible scene points";
  // Measured: medians 0.01-0.05 px, 90 % below 0.15 px (the prefiltered
  // texture differs a little between views); a wrong pose or baseline is off by > 1 px.
  EXPECT_LT(percentile(stereo_du, 0.5), 0.07);
  EXPECT_LT(percentile(stereo_dv, 0.5), 0.07);
  EXPECT_LT(percentile(temporal_du, 0.5), 0.07);
  EXPECT_LT(percentile(temporal_dv, 0.5), 0.07);
  EXPECT_LT(percentile(stereo_du, 0.9), 0.25);
  EXPECT_LT(percentile(stereo_dv, 0.9), 0.25);
  EXPECT_LT(percentile(temporal_du, 0.9), 0.25);
  EXPECT_LT(percentile(temporal_dv, 0.9), 0.25);
}

TEST(SyntheticWorld, RenderingIsDeterministicAndIndependentOfThreads)
{
  SyntheticSequenceOptions options;
  options.frames = 5;
  options.cropImages(320, 120);
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  options.render.threads = 1;
  const SyntheticWorld single = makeSyntheticWorld(options, trajectory);
  options.render.threads = 2;
  const SyntheticWorld dual = makeSyntheticWorld(options, trajectory);
  cv::Mat left_a, right_a, left_b, right_b;
  renderSyntheticFrame(single, options, trajectory, 3, left_a, right_a);
  renderSyntheticFrame(dual, options, trajectory, 3, left_b, right_b);
  EXPECT_EQ(cv::norm(left_a, left_b, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(right_a, right_b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(left_a, right_a, cv::NORM_L1), 0.0);

  SyntheticSequenceOptions other = options;
  other.seed = 2;
  const SyntheticTrajectory other_trajectory = makeSyntheticTrajectory(other);
  cv::Mat left_c, right_c;
  renderSyntheticFrame(makeSyntheticWorld(other, other_trajectory), other, other_trajectory, 3, left_c, right_c);
  EXPECT_GT(cv::norm(left_a, left_c, cv::NORM_L1), 0.0) << "another seed, another town";
}

}  // namespace
}  // namespace msd_vo
