#include "msd_vo/core/stereo_motion_estimator.h"

#include "msd_vo/core/covariance_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// KITTI-like rectified pair, 1242 x 375 images.
StereoCamera kittiCamera()
{
  StereoCamera camera;
  camera.fx = 718.856;
  camera.fy = 718.856;
  camera.cx = 607.19;
  camera.cy = 185.22;
  camera.baseline = 0.537;
  return camera;
}

/// A random rigid motion with a translation up to max_translation [m] and a rotation up to max_angle [rad].
Eigen::Isometry3d randomMotion(std::mt19937& rng, double max_translation, double max_angle)
{
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
  const Eigen::Vector3d direction = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(max_angle * unit(rng), axis).toRotationMatrix();
  motion.translation() = max_translation * unit(rng) * direction;
  return motion;
}

struct Scene
{
  std::vector<StereoCorrespondence> data;
  std::vector<int> true_inliers;  ///< ascending
};

/**
 * Points seen by the reference camera at 5-50 m, observed after the motion with Gaussian noise
 * (noise_px per coordinate); a fraction of them are mismatches moved 10-100 px in the image.
 * With reference_noise_px > 0 the points are triangulated (v of the left image) from reference
 * observations with that noise, as the pipeline does, instead of being exact.
 */
Scene makeScene(std::mt19937& rng, const StereoCamera& camera, const Eigen::Isometry3d& cur_from_ref, int count,
                double noise_px, double outlier_fraction, double reference_noise_px = 0.0)
{
  std::normal_distribution<double> reference_noise(0.0, reference_noise_px > 0.0 ? reference_noise_px : 1.0);
  std::uniform_real_distribution<double> u_dist(0.0, 1242.0);
  std::uniform_real_distribution<double> v_dist(0.0, 375.0);
  std::uniform_real_distribution<double> depth_dist(5.0, 50.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  Scene scene;
  const int outliers = static_cast<int>(std::round(outlier_fraction * count));
  while (static_cast<int>(scene.data.size()) < count)
  {
    const double z = depth_dist(rng);
    const Eigen::Vector3d point((u_dist(rng) - camera.cx) * z / camera.fx, (v_dist(rng) - camera.cy) * z / camera.fy,
                                z);
    const Eigen::Vector3d cur = cur_from_ref * point;
    if (cur.z() < 1.0)
    {
      continue;
    }
    StereoCorrespondence c;
    c.point_ref = point;
    if (reference_noise_px > 0.0)
    {
      const Eigen::Vector2d left =
          camera.projectLeft(point) + Eigen::Vector2d(reference_noise(rng), reference_noise(rng));
      const double u_right = camera.projectRight(point).x() + reference_noise(rng);
      if (left.x() - u_right < 1.0)
      {
        continue;
      }
      c.point_ref = camera.triangulate(left.x(), left.y(), left.x() - u_right);
    }
    c.left = camera.projectLeft(cur) + Eigen::Vector2d(noise(rng), noise(rng));
    c.right = camera.projectRight(cur) + Eigen::Vector2d(noise(rng), noise(rng));
    const int index = static_cast<int>(scene.data.size());
    if (index % 2 == 0 && index / 2 < outliers)
    {
      const double angle = 2.0 * kPi * unit(rng);
      const Eigen::Vector2d offset = (10.0 + 90.0 * unit(rng)) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      c.left += offset;
      c.right += offset + Eigen::Vector2d(10.0 * unit(rng) - 5.0, 0.0);
    }
    else
    {
      scene.true_inliers.push_back(index);
    }
    scene.data.push_back(c);
  }
  // Interleaved outliers above can fall short when outlier_fraction > 0.5; the tests use <= 0.5.
  return scene;
}

double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle();
}

double translationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return (a.translation() - b.translation()).norm();
}

void expectFiniteOutput(const MotionEstimate& estimate)
{
  EXPECT_TRUE(estimate.cur_from_ref.matrix().allFinite());
  EXPECT_TRUE(estimate.covariance.allFinite());
  EXPECT_TRUE(std::isfinite(estimate.rms_error_px));
  if (estimate.status != EstimateStatus::Ok)
  {
    EXPECT_FALSE(estimate.reason.empty()) << toString(estimate.status);
  }
  else
  {
    EXPECT_TRUE(estimate.reason.empty()) << estimate.reason;
  }
}

void expectSymmetricPositiveDefinite(const Matrix6d& covariance)
{
  ASSERT_TRUE(covariance.allFinite());
  EXPECT_EQ((covariance - covariance.transpose()).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(covariance);
  EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0);
}

TEST(StereoMotionEstimator, PerturbationRoundTrip)
{
  std::mt19937 rng(1);
  std::normal_distribution<double> gauss(0.0, 0.3);
  for (int trial = 0; trial < 50; ++trial)
  {
    const Eigen::Isometry3d motion = randomMotion(rng, 2.0, 30.0 * kDeg);
    Vector6d delta;
    for (int k = 0; k < 6; ++k)
    {
      delta[k] = gauss(rng);
    }
    const Eigen::Isometry3d perturbed = applyLeftPerturbation(delta, motion);
    EXPECT_LT((leftPerturbationBetween(perturbed, motion) - delta).norm(), 1e-12);
    EXPECT_LT((perturbed.linear() - Eigen::AngleAxisd(delta.tail<3>().norm(), delta.tail<3>().normalized()) *
                                        motion.linear())
                  .norm(),
              1e-12);
  }
  EXPECT_TRUE(applyLeftPerturbation(Vector6d::Zero(), Eigen::Isometry3d::Identity()).isApprox(
      Eigen::Isometry3d::Identity()));
}

TEST(StereoMotionEstimator, JacobianMatchesCentralDifferences)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> lateral(-10.0, 10.0);
  std::uniform_real_distribution<double> depth(3.0, 50.0);
  const double step = 1e-6;
  for (int trial = 0; trial < 100; ++trial)
  {
    const Eigen::Isometry3d motion = randomMotion(rng, 2.0, 10.0 * kDeg);
    StereoCorrespondence c;
    c.point_ref = Eigen::Vector3d(lateral(rng), 0.3 * lateral(rng), depth(rng));
    c.left = Eigen::Vector2d(600.0, 180.0);
    c.right = Eigen::Vector2d(590.0, 181.0);
    Eigen::Vector4d r;
    Eigen::Matrix<double, 4, 6> analytic;
    ASSERT_TRUE(StereoMotionEstimator::residual(camera, c, motion, &r, &analytic));
    for (int k = 0; k < 6; ++k)
    {
      Vector6d delta = Vector6d::Zero();
      delta[k] = step;
      Eigen::Vector4d plus;
      Eigen::Vector4d minus;
      ASSERT_TRUE(StereoMotionEstimator::residual(camera, c, applyLeftPerturbation(delta, motion), &plus, nullptr));
      ASSERT_TRUE(StereoMotionEstimator::residual(camera, c, applyLeftPerturbation(-delta, motion), &minus, nullptr));
      const Eigen::Vector4d numeric = (plus - minus) / (2.0 * step);
      const double scale = std::max(analytic.col(k).norm(), 1.0);
      EXPECT_LT((numeric - analytic.col(k)).norm() / scale, 1e-6) << "trial " << trial << " column " << k;
    }
  }
}

TEST(StereoMotionEstimator, TriangulationJacobianMatchesCentralDifferences)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u_dist(0.0, 1242.0);
  std::uniform_real_distribution<double> v_dist(0.0, 375.0);
  std::uniform_real_distribution<double> disparity_dist(2.0, 80.0);
  const double step = 1e-4;
  for (int trial = 0; trial < 50; ++trial)
  {
    const Eigen::Vector3d pixels(u_dist(rng), v_dist(rng), 0.0);
    const double u_right = pixels.x() - disparity_dist(rng);
    const Eigen::Vector3d observation(pixels.x(), pixels.y(), u_right);
    auto triangulate = [&camera](const Eigen::Vector3d& o) { return camera.triangulate(o[0], o[1], o[0] - o[2]); };
    const Eigen::Matrix3d analytic = StereoMotionEstimator::triangulationJacobian(camera, triangulate(observation));
    for (int k = 0; k < 3; ++k)
    {
      const Eigen::Vector3d offset = step * Eigen::Vector3d::Unit(k);
      const Eigen::Vector3d numeric =
          (triangulate(observation + offset) - triangulate(observation - offset)) / (2.0 * step);
      EXPECT_LT((numeric - analytic.col(k)).norm() / std::max(analytic.col(k).norm(), 1e-3), 1e-6)
          << "trial " << trial << " column " << k;
    }
  }
}

TEST(StereoMotionEstimator, ResidualRejectsPointsBehindTheCamera)
{
  StereoCorrespondence c;
  c.point_ref = Eigen::Vector3d(1.0, 0.0, -5.0);
  Eigen::Vector4d r = Eigen::Vector4d::Constant(7.0);
  EXPECT_FALSE(StereoMotionEstimator::residual(kittiCamera(), c, Eigen::Isometry3d::Identity(), &r, nullptr));
  EXPECT_EQ(r, Eigen::Vector4d::Constant(7.0));
}

TEST(StereoMotionEstimator, RecoversExactMotionFromNoiseFreeData)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(3);
  StereoMotionEstimator estimator;
  for (int trial = 0; trial < 20; ++trial)
  {
    const Eigen::Isometry3d truth = randomMotion(rng, 2.0, 5.0 * kDeg);
    const Scene scene = makeScene(rng, camera, truth, 100, 0.0, 0.0);
    const MotionEstimate estimate = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
    ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
    EXPECT_LT(translationError(estimate.cur_from_ref, truth), 1e-9) << "trial " << trial;
    EXPECT_LT(rotationError(estimate.cur_from_ref, truth), 1e-9) << "trial " << trial;
    EXPECT_EQ(estimate.inliers, scene.true_inliers);
    EXPECT_LT(estimate.rms_error_px, 1e-6);
    expectSymmetricPositiveDefinite(estimate.covariance);
  }
}

TEST(StereoMotionEstimator, SolveSubsetConvergesAndReportsNormalMatrix)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(4);
  const Eigen::Isometry3d truth = randomMotion(rng, 1.0, 3.0 * kDeg);
  const Scene scene = makeScene(rng, camera, truth, 30, 0.0, 0.0);
  StereoMotionEstimator estimator;
  const std::vector<int> subset = { 0, 5, 11, 17, 29 };
  const SubsetSolution solution = estimator.solveSubset(camera, scene.data, subset, Eigen::Isometry3d::Identity());
  ASSERT_TRUE(solution.converged);
  EXPECT_GT(solution.iterations, 1);
  EXPECT_EQ(solution.points_used, 5);
  EXPECT_LT(translationError(solution.cur_from_ref, truth), 1e-9);
  Matrix6d expected = Matrix6d::Zero();
  for (const int index : subset)
  {
    Eigen::Vector4d r;
    Eigen::Matrix<double, 4, 6> j;
    ASSERT_TRUE(StereoMotionEstimator::residual(camera, scene.data[index], solution.cur_from_ref, &r, &j));
    expected += j.transpose() * j;
  }
  EXPECT_LT((solution.normal_matrix - expected).norm(), 1e-9 * expected.norm());
  // Out-of-range indices are ignored; two points alone cannot fix six unknowns.
  const SubsetSolution too_few = estimator.solveSubset(camera, scene.data, { 0, 1, 99, -1 }, truth);
  EXPECT_FALSE(too_few.converged);
}

TEST(StereoMotionEstimator, RansacRejectsHalfOutliers)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(5);
  StereoMotionEstimator estimator;
  for (int trial = 0; trial < 10; ++trial)
  {
    const Eigen::Isometry3d truth = randomMotion(rng, 2.0, 5.0 * kDeg);
    const Scene scene = makeScene(rng, camera, truth, 200, 0.0, 0.5);
    const MotionEstimate estimate = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
    ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
    EXPECT_LT(translationError(estimate.cur_from_ref, truth), 1e-9);
    EXPECT_LT(rotationError(estimate.cur_from_ref, truth), 1e-9);
    EXPECT_EQ(estimate.inliers, scene.true_inliers);
  }
}

/// Fraction of the true inliers found (recall) and of the found that are true (precision).
void inlierQuality(const std::vector<int>& found, const std::vector<int>& truth, double* recall, double* precision)
{
  const std::set<int> true_set(truth.begin(), truth.end());
  int hits = 0;
  for (const int index : found)
  {
    hits += static_cast<int>(true_set.count(index));
  }
  *recall = static_cast<double>(hits) / truth.size();
  *precision = found.empty() ? 0.0 : static_cast<double>(hits) / found.size();
}

TEST(StereoMotionEstimator, RansacWithNoiseAndHalfOutliers)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(6);
  EstimatorParams params;
  // The residual norm of 4 coordinates with 1 px noise each stays below 3.6 px in 99 % of the cases.
  params.inlier_threshold_px = 4.0;
  for (const bool robust : { false, true })
  {
    params.robust_final = robust;
    StereoMotionEstimator estimator(params);
    for (int trial = 0; trial < 10; ++trial)
    {
      const Eigen::Isometry3d truth = randomMotion(rng, 2.0, 5.0 * kDeg);
      const Scene scene = makeScene(rng, camera, truth, 300, 1.0, 0.5);
      const MotionEstimate estimate = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
      ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
      EXPECT_LT(translationError(estimate.cur_from_ref, truth), 0.02) << "robust " << robust << " trial " << trial;
      EXPECT_LT(rotationError(estimate.cur_from_ref, truth), 0.05 * kDeg) << "robust " << robust << " trial " << trial;
      double recall = 0.0;
      double precision = 0.0;
      inlierQuality(estimate.inliers, scene.true_inliers, &recall, &precision);
      EXPECT_GT(recall, 0.95) << "robust " << robust << " trial " << trial;
      EXPECT_GT(precision, 0.98) << "robust " << robust << " trial " << trial;
      EXPECT_GT(estimate.rms_error_px, 0.7);
      EXPECT_LT(estimate.rms_error_px, 1.2);
      expectSymmetricPositiveDefinite(estimate.covariance);
    }
  }
}

TEST(StereoMotionEstimator, AdaptiveTerminationStopsEarlyOnCleanData)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(7);
  const Eigen::Isometry3d truth = randomMotion(rng, 1.0, 2.0 * kDeg);
  const Scene scene = makeScene(rng, camera, truth, 200, 0.0, 0.1);
  EstimatorParams params;
  params.ransac_min_iterations = 20;
  const MotionEstimate early = StereoMotionEstimator(params).estimate(camera, scene.data, truth);
  ASSERT_EQ(early.status, EstimateStatus::Ok) << early.reason;
  EXPECT_EQ(early.ransac_iterations_run, 20);
  params.ransac_confidence = 1.0;
  const MotionEstimate full = StereoMotionEstimator(params).estimate(camera, scene.data, truth);
  ASSERT_EQ(full.status, EstimateStatus::Ok) << full.reason;
  EXPECT_EQ(full.ransac_iterations_run, params.ransac_iterations);
}

bool bitwiseEqual(const MotionEstimate& a, const MotionEstimate& b)
{
  return a.status == b.status && a.reason == b.reason &&
         std::memcmp(a.cur_from_ref.data(), b.cur_from_ref.data(), sizeof(double) * 16) == 0 &&
         std::memcmp(a.covariance.data(), b.covariance.data(), sizeof(double) * 36) == 0 && a.inliers == b.inliers &&
         std::memcmp(&a.rms_error_px, &b.rms_error_px, sizeof(double)) == 0 &&
         a.ransac_iterations_run == b.ransac_iterations_run && a.gauss_newton_iterations == b.gauss_newton_iterations;
}

TEST(StereoMotionEstimator, DeterministicAndIndependentOfEarlierCalls)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(8);
  const Eigen::Isometry3d truth = randomMotion(rng, 2.0, 5.0 * kDeg);
  const Scene scene = makeScene(rng, camera, truth, 300, 1.0, 0.4);
  const Scene other = makeScene(rng, camera, randomMotion(rng, 2.0, 5.0 * kDeg), 100, 1.0, 0.2);
  EstimatorParams params;
  params.inlier_threshold_px = 4.0;
  StereoMotionEstimator estimator(params);
  const MotionEstimate first = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(first.status, EstimateStatus::Ok) << first.reason;
  estimator.estimate(camera, other.data, Eigen::Isometry3d::Identity());
  const MotionEstimate second = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(bitwiseEqual(first, second));
  const MotionEstimate fresh =
      StereoMotionEstimator(params).estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(bitwiseEqual(first, fresh));

  for (const unsigned int seed : { 1u, 7u, 12345u })
  {
    params.seed = seed;
    const MotionEstimate seeded =
        StereoMotionEstimator(params).estimate(camera, scene.data, Eigen::Isometry3d::Identity());
    ASSERT_EQ(seeded.status, EstimateStatus::Ok) << seeded.reason;
    EXPECT_LT(translationError(seeded.cur_from_ref, truth), 0.02) << "seed " << seed;
    EXPECT_LT(rotationError(seeded.cur_from_ref, truth), 0.05 * kDeg) << "seed " << seed;
  }
}

TEST(StereoMotionEstimator, CovarianceIsConsistentWithTheError)
{
  // Mean NEES of the error [rho; phi] over many trials with 1 px noise: 6 for a consistent covariance.
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(9);
  EstimatorParams params;
  params.covariance_scale = 1.0;  // the model itself; the default adds the calibration for real images
  params.covariance_residual_exponent = 0.0;
  params.inlier_threshold_px = 5.0;
  StereoMotionEstimator estimator(params);
  const int trials = 200;
  double nees_sum = 0.0;
  for (int trial = 0; trial < trials; ++trial)
  {
    const Eigen::Isometry3d truth = randomMotion(rng, 2.0, 5.0 * kDeg);
    const Scene scene = makeScene(rng, camera, truth, 100, 1.0, 0.1);
    const MotionEstimate estimate = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
    ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
    expectSymmetricPositiveDefinite(estimate.covariance);
    const Vector6d error = leftPerturbationBetween(estimate.cur_from_ref, truth);
    nees_sum += error.dot(estimate.covariance.ldlt().solve(error));
  }
  const double mean_nees = nees_sum / trials;
  RecordProperty("mean_nees", std::to_string(mean_nees));
  std::cout << "mean NEES over " << trials << " trials: " << mean_nees << std::endl;
  EXPECT_GT(mean_nees, 4.0);
  EXPECT_LT(mean_nees, 8.0);
}

TEST(StereoMotionEstimator, ReferenceNoiseModelKeepsTheCovarianceConsistent)
{
  // Points triangulated from noisy reference observations: their depth error makes the plain
  // s^2 (J^T J)^-1 overconfident; reference_noise_ratio = 1 models it.
  const StereoCamera camera = kittiCamera();
  EstimatorParams params;
  params.covariance_scale = 1.0;  // the model itself; the default adds the calibration for real images
  params.covariance_residual_exponent = 0.0;
  params.inlier_threshold_px = 4.0;
  double mean_nees[2] = { 0.0, 0.0 };
  for (const int model : { 0, 1 })
  {
    std::mt19937 rng(13);
    params.reference_noise_ratio = model;
    StereoMotionEstimator estimator(params);
    const int trials = 200;
    double nees_sum = 0.0;
    for (int trial = 0; trial < trials; ++trial)
    {
      const Eigen::Isometry3d truth = randomMotion(rng, 1.5, 2.0 * kDeg);
      const Scene scene = makeScene(rng, camera, truth, 150, 0.5, 0.1, 0.5);
      const MotionEstimate estimate = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
      ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
      expectSymmetricPositiveDefinite(estimate.covariance);
      const Vector6d error = leftPerturbationBetween(estimate.cur_from_ref, truth);
      nees_sum += error.dot(estimate.covariance.ldlt().solve(error));
    }
    mean_nees[model] = nees_sum / trials;
  }
  std::cout << "mean NEES with triangulated reference points: " << mean_nees[0] << " (reference_noise_ratio 0), "
            << mean_nees[1] << " (1)" << std::endl;
  RecordProperty("mean_nees_triangulated_plain", std::to_string(mean_nees[0]));
  RecordProperty("mean_nees_triangulated_modelled", std::to_string(mean_nees[1]));
  EXPECT_GT(mean_nees[1], 4.0);
  EXPECT_LT(mean_nees[1], 8.0);
}

/**
 * Points at 5-50 m observed in both stereo pairs (reference and current) with Gaussian noise; the
 * point_ref given to the estimator is triangulated from the noisy reference observations, as the
 * pipeline does. Every right-image u (reference and current) is shifted by disparity_offset_px,
 * as a slightly mis-rectified pair would, and moved by right_scale_px (u - cx) / cx, as a right
 * camera whose focal length is off by the fraction right_scale_px / cx would.
 */
std::vector<StereoCorrespondence> makeTwoViewScene(std::mt19937& rng, const StereoCamera& camera,
                                                   const Eigen::Isometry3d& cur_from_ref, int count, double noise_px,
                                                   double disparity_offset_px, double right_scale_px = 0.0)
{
  const auto scaled = [&](const Eigen::Vector2d& right) {
    return Eigen::Vector2d(right.x() + right_scale_px * (right.x() - camera.cx) / camera.cx, right.y());
  };
  std::uniform_real_distribution<double> u_dist(0.0, 1242.0);
  std::uniform_real_distribution<double> v_dist(0.0, 375.0);
  std::uniform_real_distribution<double> depth_dist(5.0, 50.0);
  std::normal_distribution<double> noise(0.0, noise_px > 0.0 ? noise_px : 1.0);
  auto jitter = [&]() { return noise_px > 0.0 ? noise(rng) : 0.0; };
  std::vector<StereoCorrespondence> data;
  while (static_cast<int>(data.size()) < count)
  {
    const double z = depth_dist(rng);
    const Eigen::Vector3d point((u_dist(rng) - camera.cx) * z / camera.fx, (v_dist(rng) - camera.cy) * z / camera.fy,
                                z);
    const Eigen::Vector3d cur = cur_from_ref * point;
    if (cur.z() < 1.0)
      continue;
    StereoCorrespondence c;
    c.ref_left = camera.projectLeft(point) + Eigen::Vector2d(jitter(), jitter());
    c.ref_right = scaled(camera.projectRight(point)) + Eigen::Vector2d(disparity_offset_px + jitter(), jitter());
    const double disparity = c.ref_left.x() - c.ref_right.x();
    if (disparity < 1.0)
      continue;
    c.point_ref = camera.triangulate(c.ref_left.x(), c.ref_left.y(), disparity);
    c.left = camera.projectLeft(cur) + Eigen::Vector2d(jitter(), jitter());
    c.right = scaled(camera.projectRight(cur)) + Eigen::Vector2d(disparity_offset_px + jitter(), jitter());
    data.push_back(c);
  }
  return data;
}

TEST(StereoMotionEstimator, JointRefinementFindsTheDisparityOffset)
{
  // A 0.3 px disparity offset biases every triangulated depth (far points most) and with it the
  // translation; the two-frame refinement with the offset as an unknown recovers both.
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(21);
  const Eigen::Isometry3d truth = randomMotion(rng, 1.5, 2.0 * kDeg);
  const std::vector<StereoCorrespondence> data = makeTwoViewScene(rng, camera, truth, 200, 0.0, 0.3);

  EstimatorParams plain;
  plain.joint_refinement = false;
  const MotionEstimate biased = StereoMotionEstimator(plain).estimate(camera, data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(biased.status, EstimateStatus::Ok) << biased.reason;

  EstimatorParams joint;
  joint.inlier_threshold_px = 2.0;  // the offset leaves up to ~1 px of residual before it is estimated
  const MotionEstimate estimate = StereoMotionEstimator(joint).estimate(camera, data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
  expectFiniteOutput(estimate);
  EXPECT_NEAR(estimate.disparity_offset_px, 0.3, 1e-6);
  EXPECT_GT(estimate.disparity_offset_information, 0.0);
  EXPECT_LT(translationError(estimate.cur_from_ref, truth), 1e-6);
  EXPECT_LT(rotationError(estimate.cur_from_ref, truth), 1e-8);
  EXPECT_GT(translationError(biased.cur_from_ref, truth), 100.0 * translationError(estimate.cur_from_ref, truth));

  // Without the offset as an unknown, the joint refinement still runs but cannot remove the bias.
  joint.estimate_disparity_offset = false;
  const MotionEstimate fixed = StereoMotionEstimator(joint).estimate(camera, data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(fixed.status, EstimateStatus::Ok) << fixed.reason;
  EXPECT_EQ(fixed.disparity_offset_px, 0.0);
  EXPECT_GT(translationError(fixed.cur_from_ref, truth), 1e-3);
}

/// The prior tests' data: 150 points with 0.2 px noise, neither offset nor scale, a random motion
/// drawn from @p seed.
std::vector<StereoCorrespondence> cleanTwoViewScene(unsigned seed)
{
  std::mt19937 rng(seed);
  const Eigen::Isometry3d truth = randomMotion(rng, 1.5, 2.0 * kDeg);
  return makeTwoViewScene(rng, kittiCamera(), truth, 150, 0.2, 0.0);
}

/// The prior tests' estimator: a 2 px inlier bound, the rest the defaults.
StereoMotionEstimator priorTestEstimator()
{
  EstimatorParams params;
  params.inlier_threshold_px = 2.0;
  return StereoMotionEstimator(params);
}

TEST(StereoMotionEstimator, JointRefinementPriorHoldsTheOffset)
{
  // A strong prior (information 1e8 / px^2) holds the correction at the prior's mean on data
  // without an offset: at 0, and at 0.04 px (an offset the earlier frames learnt but the caller
  // does not apply yet, StereoOdometry's odometry/disparity_offset_min_px).
  const StereoCamera camera = kittiCamera();
  StereoMotionEstimator estimator = priorTestEstimator();
  const std::vector<StereoCorrespondence> clean = cleanTwoViewScene(22);
  const MotionEstimate free_fit = estimator.estimate(camera, clean, Eigen::Isometry3d::Identity());
  const MotionEstimate held = estimator.estimate(camera, clean, Eigen::Isometry3d::Identity(), CorrectionPrior{ 0.0, 1e8 });
  const MotionEstimate held_off =
      estimator.estimate(camera, clean, Eigen::Isometry3d::Identity(), CorrectionPrior{ 0.04, 1e8 });
  ASSERT_EQ(free_fit.status, EstimateStatus::Ok) << free_fit.reason;
  ASSERT_EQ(held.status, EstimateStatus::Ok) << held.reason;
  ASSERT_EQ(held_off.status, EstimateStatus::Ok) << held_off.reason;
  // Free, the correction is noise of its own standard deviation (1 / sqrt(information)).
  ASSERT_GT(free_fit.disparity_offset_information, 0.0);
  const double sigma = 1.0 / std::sqrt(free_fit.disparity_offset_information);
  std::cout << "offset without prior " << free_fit.disparity_offset_px << " px, sigma " << sigma << " px" << std::endl;
  EXPECT_LT(std::abs(free_fit.disparity_offset_px), 3.0 * sigma);
  EXPECT_LT(std::abs(held.disparity_offset_px), 1e-3 * sigma);
  EXPECT_NEAR(held_off.disparity_offset_px, 0.04, 1e-3 * sigma);
  // The prior does not count as this frame's information.
  EXPECT_NEAR(held.disparity_offset_information, free_fit.disparity_offset_information,
              0.05 * free_fit.disparity_offset_information);
}

TEST(StereoMotionEstimator, JointRefinementFindsTheRightImageScale)
{
  // A right camera whose focal length is 0.1 % long (0.6 px at the image border) biases the depth
  // of the points on the two image sides in opposite directions, and so the rotation about the
  // vertical axis. The estimator reports the scale correction (its motion keeps the correction
  // the observations carry: none here); with the observations corrected by it, as StereoOdometry
  // does, the motion and the offset come out right (noise-free data: up to the correction's
  // second order, k^2 (u - cx) / cx^2 < 1e-3 px).
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(23);
  const Eigen::Isometry3d truth = randomMotion(rng, 1.5, 2.0 * kDeg);
  std::vector<StereoCorrespondence> data = makeTwoViewScene(rng, camera, truth, 200, 0.0, 0.2, 0.6);
  EstimatorParams params;
  params.inlier_threshold_px = 2.0;
  ASSERT_TRUE(params.estimate_right_scale);  // the default
  const MotionEstimate estimate = StereoMotionEstimator(params).estimate(camera, data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
  expectFiniteOutput(estimate);
  EXPECT_NEAR(estimate.right_scale_px, 0.6, 0.01);
  EXPECT_GT(estimate.right_scale_information, 0.0);

  params.estimate_right_scale = false;
  const MotionEstimate offset_only = StereoMotionEstimator(params).estimate(camera, data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(offset_only.status, EstimateStatus::Ok) << offset_only.reason;
  EXPECT_EQ(offset_only.right_scale_px, 0.0);
  EXPECT_EQ(offset_only.right_scale_information, 0.0);
  // The same motion: the scale is reported, not applied.
  EXPECT_TRUE(estimate.cur_from_ref.matrix() == offset_only.cur_from_ref.matrix());
  EXPECT_GT(rotationError(offset_only.cur_from_ref, truth), 1e-4);

  for (StereoCorrespondence& c : data)
  {
    for (Eigen::Vector2d* right : { &c.ref_right, &c.right })
      right->x() -= estimate.right_scale_px * (right->x() - camera.cx) / camera.cx;
    c.point_ref = camera.triangulate(c.ref_left.x(), c.ref_left.y(), c.ref_left.x() - c.ref_right.x());
  }
  params.estimate_right_scale = true;
  const MotionEstimate corrected = StereoMotionEstimator(params).estimate(camera, data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(corrected.status, EstimateStatus::Ok) << corrected.reason;
  std::cout << "rotation error " << rotationError(offset_only.cur_from_ref, truth) << " rad, with the observations "
            << "corrected by the reported scale " << rotationError(corrected.cur_from_ref, truth) << " rad" << std::endl;
  EXPECT_LT(rotationError(corrected.cur_from_ref, truth), 1e-6);
  EXPECT_LT(translationError(corrected.cur_from_ref, truth), 1e-4);
  EXPECT_NEAR(corrected.disparity_offset_px, 0.2, 0.01);
  EXPECT_LT(std::abs(corrected.right_scale_px), 0.01);
}

TEST(StereoMotionEstimator, RightScalePriorHoldsTheCorrectionAtItsMean)
{
  // A strong prior holds the correction at the prior's mean (what the earlier frames expect on top
  // of the correction applied); its information is not counted as this frame's.
  const StereoCamera camera = kittiCamera();
  StereoMotionEstimator estimator = priorTestEstimator();
  const std::vector<StereoCorrespondence> clean = cleanTwoViewScene(24);
  const MotionEstimate free_fit = estimator.estimate(camera, clean, Eigen::Isometry3d::Identity());
  const MotionEstimate held = estimator.estimate(camera, clean, Eigen::Isometry3d::Identity(), CorrectionPrior(),
                                                 CorrectionPrior{ 0.3, 1e8 });
  ASSERT_EQ(free_fit.status, EstimateStatus::Ok) << free_fit.reason;
  ASSERT_EQ(held.status, EstimateStatus::Ok) << held.reason;
  ASSERT_GT(free_fit.right_scale_information, 0.0);
  const double sigma = 1.0 / std::sqrt(free_fit.right_scale_information);
  std::cout << "scale without prior " << free_fit.right_scale_px << " px, sigma " << sigma << " px" << std::endl;
  EXPECT_LT(std::abs(free_fit.right_scale_px), 3.0 * sigma);
  EXPECT_NEAR(held.right_scale_px, 0.3, 1e-3 * sigma);
  EXPECT_NEAR(held.right_scale_information, free_fit.right_scale_information, 0.05 * free_fit.right_scale_information);
}

TEST(StereoMotionEstimator, JointRefinementCovarianceIsConsistent)
{
  // Noise on all four observations: the two-frame refinement's covariance (the motion block of
  // the inverse normal matrix, points and offset eliminated) explains the error.
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(23);
  EstimatorParams params;
  params.covariance_scale = 1.0;  // the model itself; the default adds the calibration for real images
  params.covariance_residual_exponent = 0.0;
  params.inlier_threshold_px = 4.0;
  StereoMotionEstimator estimator(params);
  const int trials = 200;
  double nees_sum = 0.0;
  for (int trial = 0; trial < trials; ++trial)
  {
    const Eigen::Isometry3d truth = randomMotion(rng, 1.5, 2.0 * kDeg);
    const std::vector<StereoCorrespondence> data = makeTwoViewScene(rng, camera, truth, 150, 0.5, 0.0);
    const MotionEstimate estimate = estimator.estimate(camera, data, Eigen::Isometry3d::Identity());
    ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
    expectSymmetricPositiveDefinite(estimate.covariance);
    const Vector6d error = leftPerturbationBetween(estimate.cur_from_ref, truth);
    nees_sum += error.dot(estimate.covariance.ldlt().solve(error));
  }
  const double mean_nees = nees_sum / trials;
  std::cout << "mean NEES of the two-frame refinement: " << mean_nees << std::endl;
  EXPECT_GT(mean_nees, 4.5);
  EXPECT_LT(mean_nees, 7.5);
}

TEST(StereoMotionEstimator, WeightedRefinementRecoversExactMotion)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(14);
  EstimatorParams params;
  params.reference_noise_ratio = 1.0;
  params.robust_final = true;
  StereoMotionEstimator estimator(params);
  for (int trial = 0; trial < 5; ++trial)
  {
    const Eigen::Isometry3d truth = randomMotion(rng, 2.0, 5.0 * kDeg);
    const Scene scene = makeScene(rng, camera, truth, 100, 0.0, 0.3);
    const MotionEstimate estimate = estimator.estimate(camera, scene.data, Eigen::Isometry3d::Identity());
    ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
    EXPECT_LT(translationError(estimate.cur_from_ref, truth), 1e-9);
    EXPECT_LT(rotationError(estimate.cur_from_ref, truth), 1e-9);
    EXPECT_EQ(estimate.inliers, scene.true_inliers);
    expectSymmetricPositiveDefinite(estimate.covariance);
  }
}

TEST(StereoMotionEstimator, CovarianceScaleMultipliesTheCovariance)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(10);
  const Scene scene = makeScene(rng, camera, randomMotion(rng, 1.0, 2.0 * kDeg), 100, 0.5, 0.0);
  EstimatorParams params;
  params.covariance_scale = 1.0;
  const MotionEstimate plain =
      StereoMotionEstimator(params).estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  params.covariance_scale = 4.0;
  const MotionEstimate scaled =
      StereoMotionEstimator(params).estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(plain.status, EstimateStatus::Ok) << plain.reason;
  ASSERT_EQ(scaled.status, EstimateStatus::Ok) << scaled.reason;
  EXPECT_LT((scaled.covariance - 4.0 * plain.covariance).norm(), 1e-12 * scaled.covariance.norm());
}

TEST(CovarianceCalibration, IsTheScaleAtTheReferenceResidualAndGrowsWithItsPower)
{
  EXPECT_DOUBLE_EQ(covarianceCalibration(0.2 * 0.2, 20.0, 3.5), 20.0);
  EXPECT_DOUBLE_EQ(covarianceCalibration(0.4 * 0.4, 20.0, 3.0), 160.0);
  EXPECT_DOUBLE_EQ(covarianceCalibration(0.1 * 0.1, 20.0, 2.0), 5.0);
  EXPECT_DOUBLE_EQ(covarianceCalibration(0.7 * 0.7, 20.0, 0.0), 20.0);
}

TEST(StereoMotionEstimator, CovarianceGrowsWithTheResidualByItsExponent)
{
  // 0.5 px noise: s is above the 0.2 px of the calibration, so each step of the exponent
  // multiplies the covariance by the same s / 0.2 px > 1, with the same motion; 0.05 px noise: by
  // the same factor < 1.
  const StereoCamera camera = kittiCamera();
  for (const double pixel_noise : { 0.5, 0.05 })
  {
    std::mt19937 rng(12);
    const Scene scene = makeScene(rng, camera, randomMotion(rng, 1.0, 2.0 * kDeg), 100, pixel_noise, 0.0);
    EstimatorParams params;
    std::vector<MotionEstimate> estimates;
    for (const double exponent : { 0.0, 1.0, 2.0 })
    {
      params.covariance_residual_exponent = exponent;
      estimates.push_back(StereoMotionEstimator(params).estimate(camera, scene.data, Eigen::Isometry3d::Identity()));
      ASSERT_EQ(estimates.back().status, EstimateStatus::Ok) << estimates.back().reason;
      EXPECT_TRUE(estimates.back().cur_from_ref.matrix() == estimates.front().cur_from_ref.matrix());
    }
    const double step = estimates[1].covariance(0, 0) / estimates[0].covariance(0, 0);
    // s is the estimator's residual scale (whitened by the triangulation's information), not the
    // noise itself: only its side of 0.2 px is certain.
    if (pixel_noise > 0.2)
      EXPECT_GT(step, 1.2) << pixel_noise;
    else
      EXPECT_LT(step, 0.8) << pixel_noise;
    EXPECT_LT((estimates[1].covariance - step * estimates[0].covariance).norm(),
              1e-9 * estimates[1].covariance.norm());
    EXPECT_LT((estimates[2].covariance - step * estimates[1].covariance).norm(),
              1e-9 * estimates[2].covariance.norm());
  }
}

/**
 * What a truck filling the view leaves (the truck scenario): a dozen far points (26-28 m) in a
 * strip at the image side and one near point (5 m) on the truck, which moved 0.2 m sideways with
 * it. The far points alone cannot tell a sideways translation from a yaw, so the near point
 * decides the translation, and no other point can check it.
 */
struct HiddenScene
{
  std::vector<StereoCorrespondence> data;
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  int moving_point = -1;
};

HiddenScene makeHiddenScene(const StereoCamera& camera)
{
  HiddenScene scene;
  scene.truth.linear() = Eigen::AngleAxisd(0.3 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  scene.truth.translation() = Eigen::Vector3d(0.02, 0.0, -0.6);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u_dist(40.0, 120.0);
  std::uniform_real_distribution<double> v_dist(30.0, 220.0);
  std::uniform_real_distribution<double> depth_dist(26.0, 28.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  const auto observe = [&](const Eigen::Vector3d& point, const Eigen::Vector3d& cur) {
    StereoCorrespondence c;
    c.point_ref = point;
    c.left = camera.projectLeft(cur) + Eigen::Vector2d(noise(rng), noise(rng));
    c.right = camera.projectRight(cur) + Eigen::Vector2d(noise(rng), noise(rng));
    scene.data.push_back(c);
  };
  for (int i = 0; i < 12; ++i)
  {
    const double z = depth_dist(rng);
    const Eigen::Vector3d point((u_dist(rng) - camera.cx) * z / camera.fx, (v_dist(rng) - camera.cy) * z / camera.fy,
                                z);
    observe(point, scene.truth * point);
  }
  const double z = 5.0;
  const Eigen::Vector3d near((750.0 - camera.cx) * z / camera.fx, (286.0 - camera.cy) * z / camera.fy, z);
  scene.moving_point = static_cast<int>(scene.data.size());
  observe(near, scene.truth * near + Eigen::Vector3d(0.2, 0.0, 0.0));
  return scene;
}

TEST(StereoMotionEstimator, AMotionThatRestsOnOnePointIsUnverifiable)
{
  const StereoCamera camera = kittiCamera();
  const HiddenScene scene = makeHiddenScene(camera);

  EstimatorParams unchecked;
  unchecked.max_point_information_share = 1.0;
  const MotionEstimate accepted =
      StereoMotionEstimator(unchecked).estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(accepted.status, EstimateStatus::Ok) << accepted.reason;
  EXPECT_EQ(accepted.inliers.size(), scene.data.size()) << "the moving point fits: nothing can reject it";
  EXPECT_GT(translationError(accepted.cur_from_ref, scene.truth), 0.1) << "it carries the translation";

  const MotionEstimate estimate = StereoMotionEstimator().estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  EXPECT_EQ(estimate.status, EstimateStatus::Unverifiable);
  EXPECT_EQ(estimate.dominant_point, scene.moving_point);
  EXPECT_GT(estimate.largest_point_share, 0.99);
  EXPECT_LE(estimate.largest_point_share, 1.0);
  EXPECT_NE(estimate.reason.find("the motion rests on one point"), std::string::npos) << estimate.reason;
  EXPECT_EQ(estimate.inliers.size(), scene.data.size());
  expectFiniteOutput(estimate);
}

TEST(StereoMotionEstimator, TheFarPointsStillMeasureTheRotation)
{
  const StereoCamera camera = kittiCamera();
  const HiddenScene scene = makeHiddenScene(camera);
  const StereoMotionEstimator estimator;
  std::vector<int> candidates;
  for (int i = 0; i < static_cast<int>(scene.data.size()); ++i)
  {
    if (i != scene.moving_point)
      candidates.push_back(i);  // as the odometry passes them: the full estimate's inliers but the dominant one
  }

  // The rotation started 1 degree off, the translation held at the true one, then at a prediction
  // 3 cm off (the points 20 m to the side then look turned by 0.05 degrees). The strip of points
  // holds the rotation about its own bearing by its 190 px height only: 0.01 degrees (1 sigma).
  Eigen::Isometry3d start = scene.truth;
  start.linear() = Eigen::AngleAxisd(1.0 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix() * start.linear();
  EXPECT_LT(rotationError(estimator.estimateRotation(camera, scene.data, candidates, start).cur_from_ref, scene.truth),
            0.04 * kDeg);
  start.translation() += Eigen::Vector3d(0.0, 0.0, 0.03);
  const MotionEstimate rotation = estimator.estimateRotation(camera, scene.data, candidates, start);
  ASSERT_EQ(rotation.status, EstimateStatus::Ok) << rotation.reason;
  EXPECT_EQ(rotation.cur_from_ref.translation(), start.translation()) << "held";
  EXPECT_LT(rotationError(rotation.cur_from_ref, scene.truth), 0.1 * kDeg);
  EXPECT_EQ(rotation.inliers, candidates);
  EXPECT_EQ(rotation.covariance(0, 0), MotionEstimate::kUnknownVariance);
  EXPECT_EQ(rotation.covariance(0, 5), 0.0);
  const Eigen::Matrix3d rotation_covariance = rotation.covariance.bottomRightCorner<3, 3>();
  EXPECT_EQ(rotation_covariance.llt().info(), Eigen::Success);
  EXPECT_LT(rotation.covariance(4, 4), std::pow(0.05 * kDeg, 2)) << "the yaw is measured";

  // Too few candidates: no rotation either.
  const std::vector<int> five(candidates.begin(), candidates.begin() + 5);
  const MotionEstimate none = estimator.estimateRotation(camera, scene.data, five, start);
  EXPECT_EQ(none.status, EstimateStatus::RansacFailed);
  EXPECT_EQ(none.cur_from_ref.matrix(), start.matrix());
}

TEST(StereoMotionEstimator, SpreadPointsShareTheInformation)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(5);
  const Eigen::Isometry3d truth = randomMotion(rng, 1.0, 2.0 * kDeg);
  const Scene scene = makeScene(rng, camera, truth, 100, 0.2, 0.1);
  const MotionEstimate estimate = StereoMotionEstimator().estimate(camera, scene.data, Eigen::Isometry3d::Identity());
  ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
  EXPECT_GT(estimate.largest_point_share, 0.0);
  EXPECT_LT(estimate.largest_point_share, 0.5);
  EXPECT_EQ(estimate.dominant_point, -1);
}

TEST(StereoMotionEstimator, DegenerateInputGivesAStatusAndNoNaN)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(11);
  const Eigen::Isometry3d truth = randomMotion(rng, 1.0, 2.0 * kDeg);
  const Scene scene = makeScene(rng, camera, truth, 60, 0.0, 0.0);
  StereoMotionEstimator estimator;
  const Eigen::Isometry3d identity = Eigen::Isometry3d::Identity();

  // Fewer than 3 (and fewer than min_inliers) correspondences.
  for (const int count : { 0, 2, 7 })
  {
    const std::vector<StereoCorrespondence> few(scene.data.begin(), scene.data.begin() + count);
    const MotionEstimate estimate = estimator.estimate(camera, few, identity);
    EXPECT_EQ(estimate.status, EstimateStatus::TooFewCorrespondences) << count;
    expectFiniteOutput(estimate);
  }

  // All correspondences identical: every sample is degenerate.
  const std::vector<StereoCorrespondence> identical(50, scene.data[0]);
  MotionEstimate estimate = estimator.estimate(camera, identical, identity);
  EXPECT_EQ(estimate.status, EstimateStatus::RansacFailed);
  EXPECT_NE(estimate.reason.find("were degenerate"), std::string::npos) << estimate.reason;
  expectFiniteOutput(estimate);

  // All left image points on one row (collinear): every sample is degenerate too.
  std::vector<StereoCorrespondence> collinear = scene.data;
  for (auto& c : collinear)
  {
    c.point_ref.y() = (100.0 - camera.cy) * c.point_ref.z() / camera.fy;
    c.left = camera.projectLeft(truth * c.point_ref);
    c.right = camera.projectRight(truth * c.point_ref);
    c.left.y() = 100.0;
  }
  estimate = estimator.estimate(camera, collinear, identity);
  EXPECT_EQ(estimate.status, EstimateStatus::RansacFailed);
  EXPECT_NE(estimate.reason.find("were degenerate"), std::string::npos) << estimate.reason;
  expectFiniteOutput(estimate);

  // NaN in some correspondences: they are skipped and never inliers.
  std::vector<StereoCorrespondence> with_nan = scene.data;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  with_nan[3].point_ref.x() = nan;
  with_nan[10].left.y() = nan;
  with_nan[20].right.x() = std::numeric_limits<double>::infinity();
  estimate = estimator.estimate(camera, with_nan, identity);
  ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
  EXPECT_EQ(estimate.valid_correspondences, 57);
  EXPECT_EQ(estimate.inliers.size(), 57u);
  for (const int bad : { 3, 10, 20 })
  {
    EXPECT_EQ(std::count(estimate.inliers.begin(), estimate.inliers.end(), bad), 0);
  }
  EXPECT_LT(translationError(estimate.cur_from_ref, truth), 1e-9);
  expectFiniteOutput(estimate);

  // All NaN.
  std::vector<StereoCorrespondence> all_nan(20);
  for (auto& c : all_nan)
  {
    c.point_ref.setConstant(nan);
  }
  estimate = estimator.estimate(camera, all_nan, identity);
  EXPECT_EQ(estimate.status, EstimateStatus::TooFewCorrespondences);
  expectFiniteOutput(estimate);

  // Every point behind the reference camera (and so behind the current one for a small motion).
  std::vector<StereoCorrespondence> behind = scene.data;
  for (auto& c : behind)
  {
    c.point_ref = -c.point_ref;
  }
  estimate = estimator.estimate(camera, behind, identity);
  EXPECT_NE(estimate.status, EstimateStatus::Ok);
  expectFiniteOutput(estimate);

  // Some points behind: they are outliers, the rest is estimated.
  behind = scene.data;
  for (int i = 0; i < 10; ++i)
  {
    behind[i].point_ref.z() = -behind[i].point_ref.z();
  }
  estimate = estimator.estimate(camera, behind, identity);
  ASSERT_EQ(estimate.status, EstimateStatus::Ok) << estimate.reason;
  EXPECT_EQ(estimate.inliers.front(), 10);
  EXPECT_LT(translationError(estimate.cur_from_ref, truth), 1e-9);

  // Invalid camera, prior and parameters.
  StereoCamera bad_camera = camera;
  bad_camera.baseline = 0.0;
  estimate = estimator.estimate(bad_camera, scene.data, identity);
  EXPECT_EQ(estimate.status, EstimateStatus::InvalidInput);
  expectFiniteOutput(estimate);
  Eigen::Isometry3d bad_prior = identity;
  bad_prior.translation().x() = nan;
  estimate = estimator.estimate(camera, scene.data, bad_prior);
  EXPECT_EQ(estimate.status, EstimateStatus::InvalidInput);
  expectFiniteOutput(estimate);
  bad_prior = identity;
  bad_prior.linear() *= 2.0;
  estimate = estimator.estimate(camera, scene.data, bad_prior);
  EXPECT_EQ(estimate.status, EstimateStatus::InvalidInput);
  EstimatorParams bad_params;
  bad_params.min_inliers = 2;
  estimate = StereoMotionEstimator(bad_params).estimate(camera, scene.data, identity);
  EXPECT_EQ(estimate.status, EstimateStatus::InvalidInput);
  EXPECT_NE(estimate.reason.find("min_inliers"), std::string::npos) << estimate.reason;
  expectFiniteOutput(estimate);

  // Pure outliers (observations unrelated to the points): RANSAC finds no consensus.
  std::vector<StereoCorrespondence> shuffled = scene.data;
  std::uniform_real_distribution<double> u_dist(0.0, 1242.0);
  std::uniform_real_distribution<double> v_dist(0.0, 375.0);
  for (auto& c : shuffled)
  {
    c.left = Eigen::Vector2d(u_dist(rng), v_dist(rng));
    c.right = Eigen::Vector2d(u_dist(rng), v_dist(rng));
  }
  estimate = estimator.estimate(camera, shuffled, identity);
  EXPECT_EQ(estimate.status, EstimateStatus::RansacFailed);
  expectFiniteOutput(estimate);
}

TEST(EstimatorParams, ValidateNamesTheBadField)
{
  EXPECT_EQ(EstimatorParams().validate(), "");
  EstimatorParams params;
  params.ransac_confidence = 1.5;
  EXPECT_NE(params.validate().find("ransac_confidence"), std::string::npos);
  params = EstimatorParams();
  params.inlier_threshold_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(params.validate().find("inlier_threshold_px"), std::string::npos);
  params = EstimatorParams();
  params.residual_std_floor_px = 0.0;
  EXPECT_NE(params.validate().find("residual_std_floor_px"), std::string::npos);
  params = EstimatorParams();
  params.reference_noise_ratio = -1.0;
  EXPECT_NE(params.validate().find("reference_noise_ratio"), std::string::npos);
  EXPECT_STREQ(toString(EstimateStatus::NotConverged), "not_converged");
}

}  // namespace
}  // namespace msd_vo

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
