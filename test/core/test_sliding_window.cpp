// The sliding window: the stereo reprojection cost and its Jacobians, the bundle adjustment on a
// known scene, every fallback planted, and the window inside the pipeline on the synthetic drive.

#include "msd_vo/core/sliding_window.h"
#include "msd_vo/core/stereo_odometry.h"
#include "msd_vo/core/stereo_reprojection_cost.h"
#include "msd_vo/core/window_bundle_adjuster.h"
#include "msd_vo/eval/motion_nees.h"

#include "synthetic_drive.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace msd_vo
{
namespace
{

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

Eigen::Isometry3d poseOf(double x, double y, double z, double rx, double ry, double rz)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d r(rx, ry, rz);
  if (r.norm() > 0.0)
    pose.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

TEST(StereoReprojectionCost, ResidualIsTheStereoProjectionError)
{
  const StereoCamera camera = kittiCamera();
  const Eigen::Isometry3d world_from_cam = poseOf(0.3, -0.1, 2.0, 0.02, -0.05, 0.01);
  const Eigen::Vector3d point(1.5, -0.7, 14.0);
  const Eigen::Vector3d in_cam = world_from_cam.inverse() * point;
  const Eigen::Vector2d left = camera.projectLeft(in_cam) + Eigen::Vector2d(0.3, -0.2);
  const Eigen::Vector2d right = camera.projectRight(in_cam) + Eigen::Vector2d(-0.4, 0.1);
  const StereoReprojectionCost cost(camera, world_from_cam.inverse(), left, right);
  const double zero[6] = { 0, 0, 0, 0, 0, 0 };
  double r[4];
  ASSERT_TRUE(cost(zero, point.data(), r));
  EXPECT_NEAR(r[0], -0.3, 1e-9);
  EXPECT_NEAR(r[1], 0.2, 1e-9);
  EXPECT_NEAR(r[2], 0.4, 1e-9);
  EXPECT_NEAR(r[3], -0.1, 1e-9);

  // A correction d moves the camera to world_from_cam * [R(phi) | rho]: the same residual as the
  // base pose replaced by that pose.
  const double d[6] = { 0.05, -0.02, 0.1, 0.01, 0.02, -0.03 };
  const Eigen::Isometry3d moved = applyRightCorrection(world_from_cam, d);
  const StereoReprojectionCost at_moved(camera, moved.inverse(), left, right);
  double r_moved[4];
  ASSERT_TRUE(cost(d, point.data(), r));
  ASSERT_TRUE(at_moved(zero, point.data(), r_moved));
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(r[i], r_moved[i], 1e-9) << i;

  // Behind the camera: the evaluation fails.
  const Eigen::Vector3d behind = world_from_cam * Eigen::Vector3d(0.0, 0.0, -3.0);
  EXPECT_FALSE(cost(zero, behind.data(), r));
}

TEST(StereoReprojectionCost, JacobiansMatchAutoDiffAndCentralDifferences)
{
  const StereoCamera camera = kittiCamera();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial)
  {
    const Eigen::Isometry3d world_from_cam =
        poseOf(unit(rng), 0.2 * unit(rng), 3.0 * unit(rng), 0.1 * unit(rng), 0.2 * unit(rng), 0.1 * unit(rng));
    const Eigen::Vector3d point = world_from_cam * Eigen::Vector3d(8.0 * unit(rng), 2.0 * unit(rng), 10.0 + 5.0 * unit(rng));
    const Eigen::Vector2d left(600.0 + 100.0 * unit(rng), 180.0 + 50.0 * unit(rng));
    const Eigen::Vector2d right = left - Eigen::Vector2d(20.0, 0.0);
    double correction[6];
    for (double& c : correction)
      c = 0.02 * unit(rng);
    const double* parameters[2] = { correction, point.data() };

    ceres::AutoDiffCostFunction<StereoReprojectionCost, 4, 6, 3> analytic(
        new StereoReprojectionCost(camera, world_from_cam.inverse(), left, right));
    ceres::NumericDiffCostFunction<StereoReprojectionCost, ceres::CENTRAL, 4, 6, 3> numeric(
        new StereoReprojectionCost(camera, world_from_cam.inverse(), left, right));
    const StereoReprojectionFactor factor(camera, world_from_cam.inverse(), left, right);
    double r_a[4], r_n[4], r_f[4];
    Eigen::Matrix<double, 4, 6, Eigen::RowMajor> jp_a, jp_n, jp_f;
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> jx_a, jx_n, jx_f;
    double* j_a[2] = { jp_a.data(), jx_a.data() };
    double* j_n[2] = { jp_n.data(), jx_n.data() };
    double* j_f[2] = { jp_f.data(), jx_f.data() };
    ASSERT_TRUE(analytic.Evaluate(parameters, r_a, j_a));
    ASSERT_TRUE(numeric.Evaluate(parameters, r_n, j_n));
    ASSERT_TRUE(factor.Evaluate(parameters, r_f, j_f));
    // Relative to the Jacobian's size (hundreds of px per m or rad).
    EXPECT_LT((jp_a - jp_n).norm(), 1e-6 * jp_a.norm()) << "pose, trial " << trial << "\n" << jp_a << "\n" << jp_n;
    EXPECT_LT((jx_a - jx_n).norm(), 1e-6 * jx_a.norm()) << "point, trial " << trial << "\n" << jx_a << "\n" << jx_n;
    EXPECT_GT(jp_a.norm(), 1.0);
    // The hand-written Jacobians of the factor the solver uses: the same as both.
    for (int k = 0; k < 4; ++k)
      EXPECT_NEAR(r_f[k], r_a[k], 1e-9) << k;
    EXPECT_LT((jp_f - jp_a).norm(), 1e-9 * jp_a.norm()) << "pose, trial " << trial << "\n" << jp_f << "\n" << jp_a;
    EXPECT_LT((jx_f - jx_a).norm(), 1e-9 * jx_a.norm()) << "point, trial " << trial << "\n" << jx_f << "\n" << jx_a;
    EXPECT_LT((jp_f - jp_n).norm(), 1e-6 * jp_a.norm()) << "pose, trial " << trial;
  }
}

/// Five keyframes driving forward along z past 150 points, exact observations, and the same
/// problem with the poses (but the first) and the points perturbed.
struct KnownWindow
{
  StereoCamera camera = kittiCamera();
  WindowProblem truth;
  WindowProblem perturbed;

  explicit KnownWindow(int points = 150, double noise_px = 0.0)
  {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::normal_distribution<double> noise(0.0, 1.0);
    for (int f = 0; f < 5; ++f)
      truth.poses.push_back(poseOf(0.05 * f, 0.0, 1.0 * f, 0.0, 0.01 * f, 0.0));
    for (int i = 0; i < points; ++i)
      truth.points.emplace_back(10.0 * unit(rng), 2.0 * unit(rng), 15.0 + 10.0 * unit(rng));
    for (int f = 0; f < 5; ++f)
    {
      for (int i = 0; i < points; ++i)
      {
        const Eigen::Vector3d p = truth.poses[f].inverse() * truth.points[i];
        WindowObservation o;
        o.keyframe = f;
        o.point = i;
        o.left = camera.projectLeft(p) + noise_px * Eigen::Vector2d(noise(rng), noise(rng));
        o.right = camera.projectRight(p) + noise_px * Eigen::Vector2d(noise(rng), noise(rng));
        truth.observations.push_back(o);
      }
    }
    perturbed = truth;
    for (int f = 1; f < 5; ++f)
      perturbed.poses[f] = perturbed.poses[f] * poseOf(0.03 * f, -0.02, 0.05, 0.002, -0.003, 0.001 * f);
    for (auto& p : perturbed.points)
      p += Eigen::Vector3d(0.05 * unit(rng), 0.05 * unit(rng), 0.2 * unit(rng));
  }
};

WindowParams windowParams(const std::string& solver = "ceres")
{
  WindowParams params;
  params.window_size = 5;
  params.solver = solver;
  params.loss = "huber";
  params.max_iterations = 50;
  params.function_tolerance = 1e-10;
  return params;
}

/// Every test of the adjuster runs with each minimiser (window/solver).
class WindowBundleAdjusterTest : public ::testing::TestWithParam<const char*>
{
protected:
  static WindowParams windowParams()
  {
    return msd_vo::windowParams(GetParam());
  }
};

TEST_P(WindowBundleAdjusterTest, RecoversKnownPosesAndKeepsTheOldestFixed)
{
  const KnownWindow scene;
  const WindowSolution solution = WindowBundleAdjuster(windowParams()).solve(scene.camera, scene.perturbed);
  ASSERT_EQ(solution.status, WindowStatus::Refined) << solution.reason;
  EXPECT_TRUE(solution.poses[0].matrix() == scene.perturbed.poses[0].matrix());
  for (int f = 1; f < 5; ++f)
  {
    EXPECT_LT((solution.poses[f].translation() - scene.truth.poses[f].translation()).norm(), 1e-6) << f;
    EXPECT_LT(Eigen::AngleAxisd(solution.poses[f].linear().transpose() * scene.truth.poses[f].linear()).angle(), 1e-8)
        << f;
  }
  for (std::size_t i = 0; i < scene.truth.points.size(); ++i)
    EXPECT_LT((solution.points[i] - scene.truth.points[i]).norm(), 1e-5) << i;
  EXPECT_LT(solution.final_rms_px, 1e-5);
  EXPECT_GT(solution.initial_rms_px, 1.0);
}

TEST_P(WindowBundleAdjusterTest, CovarianceOfTheLastMotionIsConsistentWithTheNoise)
{
  // 0.5 px noise on every coordinate: over 40 noise draws, the mean NEES of the newest motion
  // (6 dof) against the truth is near 6 with a calibration factor of 1.
  WindowParams params = windowParams();
  params.covariance_scale = 1.0;
  params.covariance_residual_exponent = 0.0;
  double nees = 0.0;
  const int draws = 40;
  for (int draw = 0; draw < draws; ++draw)
  {
    KnownWindow scene(150, 0.0);
    std::mt19937 rng(100 + draw);
    std::normal_distribution<double> noise(0.0, 0.5);
    for (auto& o : scene.perturbed.observations)
    {
      o.left += Eigen::Vector2d(noise(rng), noise(rng));
      o.right += Eigen::Vector2d(noise(rng), noise(rng));
    }
    const WindowSolution solution = WindowBundleAdjuster(params).solve(scene.camera, scene.perturbed);
    ASSERT_EQ(solution.status, WindowStatus::Refined) << solution.reason;
    ASSERT_TRUE(solution.has_covariance);
    const Eigen::Isometry3d estimated = solution.poses[3].inverse() * solution.poses[4];
    const Eigen::Isometry3d truth = scene.truth.poses[3].inverse() * scene.truth.poses[4];
    const Eigen::Isometry3d error = estimated.inverse() * truth;  // true = estimate * Exp(e)
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = error.translation();
    const Eigen::AngleAxisd rotation(error.linear());
    e.tail<3>() = rotation.angle() * rotation.axis();
    nees += e.dot(solution.motion_covariance.ldlt().solve(e));
  }
  nees /= draws;
  EXPECT_GT(nees, 3.0);
  EXPECT_LT(nees, 10.0);
}

TEST_P(WindowBundleAdjusterTest, CovarianceGrowsWithTheResidualByItsExponent)
{
  // The factor is covariance_scale * (s / 0.2 px)^exponent: with 0.5 px noise (s > 0.2 px) each
  // step of the exponent multiplies the covariance by the same s / 0.2 > 1, and the same poses.
  KnownWindow scene(150, 0.0);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (auto& o : scene.perturbed.observations)
  {
    o.left += Eigen::Vector2d(noise(rng), noise(rng));
    o.right += Eigen::Vector2d(noise(rng), noise(rng));
  }
  WindowParams params = windowParams();
  std::vector<WindowSolution> solutions;
  for (const double exponent : { 0.0, 1.0, 2.0 })
  {
    params.covariance_residual_exponent = exponent;
    solutions.push_back(WindowBundleAdjuster(params).solve(scene.camera, scene.perturbed));
    ASSERT_EQ(solutions.back().status, WindowStatus::Refined) << solutions.back().reason;
    ASSERT_TRUE(solutions.back().has_covariance);
    EXPECT_TRUE(solutions.back().poses[4].matrix() == solutions.front().poses[4].matrix());
  }
  const double step = solutions[1].motion_covariance(0, 0) / solutions[0].motion_covariance(0, 0);
  EXPECT_GT(step, 2.0);  // s / 0.2 px with s near 0.5 px
  EXPECT_LT(step, 3.0);
  EXPECT_LT((solutions[1].motion_covariance - step * solutions[0].motion_covariance).norm(),
            1e-9 * solutions[1].motion_covariance.norm());
  EXPECT_LT((solutions[2].motion_covariance - step * solutions[1].motion_covariance).norm(),
            1e-9 * solutions[2].motion_covariance.norm());
}

TEST_P(WindowBundleAdjusterTest, TooFewPointsFallsBack)
{
  const KnownWindow scene(10);
  const WindowSolution solution = WindowBundleAdjuster(windowParams()).solve(scene.camera, scene.perturbed);
  EXPECT_EQ(solution.status, WindowStatus::TooFewPoints);
  EXPECT_NE(solution.reason.find("min_points"), std::string::npos) << solution.reason;
  EXPECT_TRUE(solution.poses[4].matrix() == scene.perturbed.poses[4].matrix());
}

TEST_P(WindowBundleAdjusterTest, NanFallsBack)
{
  KnownWindow scene;
  scene.perturbed.points[17].y() = std::numeric_limits<double>::quiet_NaN();
  WindowSolution solution = WindowBundleAdjuster(windowParams()).solve(scene.camera, scene.perturbed);
  EXPECT_EQ(solution.status, WindowStatus::NotFinite) << solution.reason;
  scene = KnownWindow();
  scene.perturbed.observations[5].right.x() = std::numeric_limits<double>::infinity();
  solution = WindowBundleAdjuster(windowParams()).solve(scene.camera, scene.perturbed);
  EXPECT_EQ(solution.status, WindowStatus::NotFinite) << solution.reason;
  EXPECT_TRUE(solution.poses[4].matrix() == scene.perturbed.poses[4].matrix());
}

TEST_P(WindowBundleAdjusterTest, SolverFailureFallsBack)
{
  // Every point behind the newest camera: no residual can be evaluated at the start.
  KnownWindow scene;
  for (auto& p : scene.perturbed.points)
    p = scene.perturbed.poses[4] * Eigen::Vector3d(0.0, 0.0, -5.0);
  const WindowSolution solution = WindowBundleAdjuster(windowParams()).solve(scene.camera, scene.perturbed);
  EXPECT_EQ(solution.status, WindowStatus::SolverFailed) << solution.reason;
  EXPECT_TRUE(solution.poses[4].matrix() == scene.perturbed.poses[4].matrix());
}

TEST_P(WindowBundleAdjusterTest, NoConvergenceFallsBack)
{
  const KnownWindow scene;
  WindowParams params = windowParams();
  params.max_iterations = 1;
  const WindowSolution solution = WindowBundleAdjuster(params).solve(scene.camera, scene.perturbed);
  EXPECT_EQ(solution.status, WindowStatus::NotConverged) << solution.reason;
  EXPECT_TRUE(solution.poses[4].matrix() == scene.perturbed.poses[4].matrix());
}

TEST_P(WindowBundleAdjusterTest, TooLargeCorrectionFallsBack)
{
  const KnownWindow scene;  // the newest pose is 0.12 m off
  WindowParams params = windowParams();
  params.max_correction_m = 0.05;
  const WindowSolution solution = WindowBundleAdjuster(params).solve(scene.camera, scene.perturbed);
  EXPECT_EQ(solution.status, WindowStatus::TooLargeCorrection) << solution.reason;
  EXPECT_TRUE(solution.poses[4].matrix() == scene.perturbed.poses[4].matrix());
}

TEST(WindowBundleAdjuster, OwnSchurSolverFindsCeresMinimum)
{
  // 0.5 px noise and 5 % of the observations 20 px off, through the Cauchy loss: both minimisers
  // reach the same poses and points (the robust cost's minimum), to well below the noise's effect.
  KnownWindow scene;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (auto& o : scene.perturbed.observations)
  {
    o.left += Eigen::Vector2d(noise(rng), noise(rng));
    o.right += Eigen::Vector2d(noise(rng), noise(rng));
    if (unit(rng) < 0.05)
      o.left.x() += 20.0;
  }
  WindowParams params = windowParams();
  params.loss = "cauchy";
  params.solver = "ceres";
  const WindowSolution ceres_solution = WindowBundleAdjuster(params).solve(scene.camera, scene.perturbed);
  params.solver = "own_schur";
  const WindowSolution own = WindowBundleAdjuster(params).solve(scene.camera, scene.perturbed);
  ASSERT_EQ(ceres_solution.status, WindowStatus::Refined) << ceres_solution.reason;
  ASSERT_EQ(own.status, WindowStatus::Refined) << own.reason;
  for (int f = 1; f < 5; ++f)
  {
    // The noise moves the poses by centimetres from the truth.
    EXPECT_GT((ceres_solution.poses[f].translation() - scene.truth.poses[f].translation()).norm(), 1e-4) << f;
    EXPECT_LT((own.poses[f].translation() - ceres_solution.poses[f].translation()).norm(), 1e-6) << f;
    EXPECT_LT(Eigen::AngleAxisd(own.poses[f].linear().transpose() * ceres_solution.poses[f].linear()).angle(), 1e-8)
        << f;
  }
  for (std::size_t i = 0; i < scene.truth.points.size(); ++i)
    EXPECT_LT((own.points[i] - ceres_solution.points[i]).norm(), 1e-5) << i;
  EXPECT_NEAR(own.final_rms_px, ceres_solution.final_rms_px, 1e-9);
  ASSERT_TRUE(own.has_covariance);
  ASSERT_TRUE(ceres_solution.has_covariance);
  EXPECT_LT((own.motion_covariance - ceres_solution.motion_covariance).norm(), 1e-6 * ceres_solution.motion_covariance.norm());
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, WindowBundleAdjusterTest, ::testing::Values("ceres", "own_schur"));

TEST(SlidingWindow, KeepsTheLastKeyframesAndTheirTracks)
{
  WindowParams params;
  params.window_size = 3;
  SlidingWindow window(params);
  window.restart(Eigen::Isometry3d::Identity());
  window.observeNewest(TrackObservation{ 0, { 100, 100 }, { 90, 100 } });
  window.observeNewest(TrackObservation{ 1, { 200, 100 }, { 190, 100 } });
  window.addKeyframe(Eigen::Isometry3d::Identity(), { TrackObservation{ 0, { 101, 100 }, { 91, 100 } } });
  window.addKeyframe(Eigen::Isometry3d::Identity(), { TrackObservation{ 2, { 300, 100 }, { 290, 100 } } });
  EXPECT_EQ(window.keyframes(), 3);
  EXPECT_EQ(window.tracks(), 3);
  // The first keyframe drops out: track 1 was only seen there.
  window.addKeyframe(Eigen::Isometry3d::Identity(), {});
  EXPECT_EQ(window.keyframes(), 3);
  EXPECT_EQ(window.tracks(), 2);
  window.clear();
  EXPECT_EQ(window.keyframes(), 0);
  EXPECT_EQ(window.tracks(), 0);
}

/// Restarts @p window at KnownWindow's first pose with observations(0), then adds its keyframes
/// 1-4 with observations(f).
void feedKnownWindow(const KnownWindow& scene, const std::function<std::vector<TrackObservation>(int)>& observations,
                     SlidingWindow* window)
{
  window->restart(scene.truth.poses[0]);
  for (const TrackObservation& o : observations(0))
    window->observeNewest(o);
  for (int f = 1; f < 5; ++f)
    window->addKeyframe(scene.truth.poses[f], observations(f));
}

TEST(SlidingWindow, ATrackThatDoesNotFitTheRefinedWindowLeavesIt)
{
  // KnownWindow's five keyframes and 150 static points as tracks 0..149, and track 150, a point
  // that moves 0.4 m sideways from one keyframe to the next (a car crossing at 4 m/s, 10 Hz).
  const KnownWindow scene(150, 0.0);
  WindowParams params = windowParams();
  params.outlier_median_factor = 0.0;  // the rule for single observations, tested below, stays out
  params.outlier_threshold_px = 2.0;
  const int moving = 150;
  auto observations = [&](int f) {
    std::vector<TrackObservation> out;
    for (int i = 0; i <= moving; ++i)
    {
      const Eigen::Vector3d world = i < moving ? scene.truth.points[i] : Eigen::Vector3d(0.4 * f, 0.0, 20.0);
      const Eigen::Vector3d p = scene.truth.poses[f].inverse() * world;
      out.push_back(TrackObservation{ i, scene.camera.projectLeft(p), scene.camera.projectRight(p) });
    }
    return out;
  };
  for (const double threshold : { 0.0, 2.0 })
  {
    params.outlier_threshold_px = threshold;
    SlidingWindow window(params);
    feedKnownWindow(scene, observations, &window);
    ASSERT_EQ(window.tracks(), 151);
    const WindowSolution solution = window.refine(scene.camera);
    ASSERT_EQ(solution.status, WindowStatus::Refined) << solution.reason;
    Eigen::Vector3d point;
    int seen = 0;
    if (threshold == 0.0)
    {
      EXPECT_EQ(solution.rejected_tracks, 0);
      EXPECT_EQ(window.tracks(), 151);
      EXPECT_TRUE(window.refinedPoint(moving, &point, &seen));
      continue;
    }
    EXPECT_EQ(solution.rejected_tracks, 1) << "only the moving point should leave the window";
    EXPECT_EQ(window.tracks(), 150);
    EXPECT_FALSE(window.refinedPoint(moving, &point, &seen));
    ASSERT_TRUE(window.refinedPoint(0, &point, &seen));
    EXPECT_EQ(seen, 5);
    // Later observations of the rejected track are ignored while it is still offered...
    window.addKeyframe(scene.truth.poses[4], { TrackObservation{ moving, { 600, 180 }, { 560, 180 } } });
    EXPECT_EQ(window.tracks(), 150);
    // ... and its id is forgotten once it has not been offered for window_size keyframes.
    for (int k = 0; k <= params.window_size; ++k)
      window.addKeyframe(scene.truth.poses[4], {});
    window.addKeyframe(scene.truth.poses[4], { TrackObservation{ moving, { 600, 180 }, { 560, 180 } } });
    EXPECT_EQ(window.tracks(), 1);
  }
}

TEST(SlidingWindow, AnObservationThatDoesNotFitTheRefinedWindowLeavesItByTheMedianError)
{
  // KnownWindow's five keyframes and 150 tracks with noisy observations; track 7's observation in
  // keyframe 2 jumped by @p jump_px sideways in both images (a match to a neighbouring corner).
  auto refined = [](double noise_px, double jump_px, double factor, int* seen, int min_points = 0) {
    const KnownWindow scene(150, noise_px);
    auto observations = [&](int f) {
      std::vector<TrackObservation> out;
      for (const WindowObservation& o : scene.truth.observations)
      {
        if (o.keyframe != f)
          continue;
        out.push_back(TrackObservation{ o.point, o.left, o.right });
        if (o.point == 7 && f == 2)
        {
          out.back().left.x() += jump_px;
          out.back().right.x() += jump_px;
        }
      }
      return out;
    };
    WindowParams params = windowParams();
    params.outlier_median_factor = factor;
    params.outlier_min_points = min_points;
    SlidingWindow window(params);
    feedKnownWindow(scene, observations, &window);
    const WindowSolution solution = window.refine(scene.camera);
    EXPECT_EQ(solution.status, WindowStatus::Refined) << solution.reason;
    Eigen::Vector3d point;
    EXPECT_TRUE(window.refinedPoint(7, &point, seen)) << "the track stays";
    int others = 0;
    EXPECT_TRUE(window.refinedPoint(8, &point, &others));
    EXPECT_EQ(others, 5);
    EXPECT_EQ(window.tracks(), 150);
    return solution.rejected_observations;
  };
  int seen = 0;
  // 0.2 px of noise: a median error of about 0.35 px, so a bound of about 2.8 px at factor 8.
  EXPECT_EQ(refined(0.2, 6.0, 8.0, &seen), 1);
  EXPECT_EQ(seen, 4) << "only the jumped observation leaves";
  EXPECT_EQ(refined(0.2, 1.5, 8.0, &seen), 0) << "within the noise's bound";
  EXPECT_EQ(seen, 5);
  EXPECT_EQ(refined(0.2, 6.0, 0.0, &seen), 0) << "factor 0 keeps every observation";
  EXPECT_EQ(seen, 5);
  // With a tenth of the noise the same 1.5 px jump is beyond the bound (0.5 px at least).
  EXPECT_EQ(refined(0.02, 1.5, 8.0, &seen), 1);
  EXPECT_EQ(seen, 4);
  // Exact observations: the 0.5 px floor keeps them all.
  EXPECT_EQ(refined(0.0, 0.0, 8.0, &seen), 0);
  EXPECT_EQ(seen, 5);
  // window/outlier_min_points: the rule needs a window of that many points (this one has 150).
  EXPECT_EQ(refined(0.2, 6.0, 8.0, &seen, 150), 1);
  EXPECT_EQ(seen, 4);
  EXPECT_EQ(refined(0.2, 6.0, 8.0, &seen, 151), 0) << "too few points";
  EXPECT_EQ(seen, 5);
}

TEST(SlidingWindow, ALostTrackIsRejoinedWhereItsPointProjectsNearestFirst)
{
  // KnownWindow's 150 points: tracks 0..99 seen by all five keyframes, 100..149 lost by the newest.
  const KnownWindow scene(150, 0.0);
  auto observations = [&](int f) {
    std::vector<TrackObservation> out;
    for (int i = 0; i < 150; ++i)
    {
      if (i >= 100 && f == 4)
        continue;
      const Eigen::Vector3d p = scene.truth.poses[f].inverse() * scene.truth.points[i];
      out.push_back(TrackObservation{ i, scene.camera.projectLeft(p), scene.camera.projectRight(p) });
    }
    return out;
  };
  // Observations of the newest keyframe near where track @p i projects.
  auto near = [&](int i, double du_left, double dv, double du_right) {
    const Eigen::Vector3d p = scene.truth.poses[4].inverse() * scene.truth.points[i];
    return TrackObservation{ -1, scene.camera.projectLeft(p) + Eigen::Vector2d(du_left, dv),
                             scene.camera.projectRight(p) + Eigen::Vector2d(du_right, dv) };
  };
  const std::vector<TrackObservation> candidates = {
    near(100, 0.3, -0.2, 0.3),  // lost, within 1 px: rejoined
    near(101, 1.5, 0.0, 1.5),   // lost, 1.5 px off: not
    near(102, 0.0, 0.0, 1.5),   // lost, the right image 1.5 px off: not
    near(0, 0.0, 0.0, 0.0),     // seen by the newest keyframe: never
    near(103, 0.6, 0.0, 0.0),   // two near track 103: the nearer one takes it
    near(103, 0.2, 0.0, 0.0),
  };
  WindowParams params = windowParams();
  params.rejoin_tracks_px = 1.0;
  SlidingWindow window(params);
  feedKnownWindow(scene, observations, &window);
  // No track has a refined point before the first refinement.
  EXPECT_EQ(window.rejoinTracks(scene.camera, candidates), std::vector<int>(candidates.size(), -1));
  ASSERT_EQ(window.refine(scene.camera).status, WindowStatus::Refined);
  EXPECT_EQ(window.rejoinTracks(scene.camera, candidates), (std::vector<int>{ 100, -1, -1, -1, -1, 103 }));
  // 0 turns it off.
  params.rejoin_tracks_px = 0.0;
  SlidingWindow off(params);
  feedKnownWindow(scene, observations, &off);
  ASSERT_EQ(off.refine(scene.camera).status, WindowStatus::Refined);
  EXPECT_EQ(off.rejoinTracks(scene.camera, candidates), std::vector<int>(candidates.size(), -1));
}

TEST(SlidingWindow, OnlyTracksSeenByEnoughKeyframesEnterTheRefinement)
{
  // KnownWindow's 150 points: tracks 0..99 seen by all five keyframes, 100..149 by the last two.
  const KnownWindow scene(150, 0.0);
  auto observations = [&](int f) {
    std::vector<TrackObservation> out;
    for (int i = 0; i < 150; ++i)
    {
      if (i >= 100 && f < 3)
        continue;
      const Eigen::Vector3d p = scene.truth.poses[f].inverse() * scene.truth.points[i];
      out.push_back(TrackObservation{ i, scene.camera.projectLeft(p), scene.camera.projectRight(p) });
    }
    return out;
  };
  for (const int min_keyframes : { 2, 3 })
  {
    WindowParams params = windowParams();
    params.min_track_keyframes = min_keyframes;
    SlidingWindow window(params);
    feedKnownWindow(scene, observations, &window);
    const WindowSolution solution = window.refine(scene.camera);
    ASSERT_EQ(solution.status, WindowStatus::Refined) << solution.reason;
    EXPECT_EQ(solution.points.size(), min_keyframes == 2 ? 150u : 100u) << min_keyframes;
    Eigen::Vector3d point;
    int seen = 0;
    EXPECT_EQ(window.refinedPoint(120, &point, &seen), min_keyframes == 2) << min_keyframes;
  }
}

// ---------------------------------------------------------------------------------------------
// The window in the pipeline.

const SyntheticDrive& drive()
{
  static const SyntheticDrive instance(40);
  return instance;
}

std::vector<FrameResult> runWith(const WindowParams& window)
{
  StereoOdometryParams params;
  params.window = window;
  StereoOdometry odometry(drive().options.camera, params);
  std::vector<FrameResult> results;
  drive().feed(odometry, 0, drive().options.frames, &results);
  return results;
}

double finalPositionError(const std::vector<FrameResult>& results)
{
  return (results.back().pose.translation() - drive().ground_truth[results.size() - 1].translation()).norm();
}

TEST(SlidingWindowPipeline, RefinesKeyframesAndTracksFeaturesOverSeveralFrames)
{
  // window_size 1 against a window of 8 keyframes.
  WindowParams window;
  window.window_size = 1;
  const std::vector<FrameResult> frame_to_frame = runWith(window);
  window = WindowParams();
  window.window_size = 8;  // the best measured (README, Sliding window)
  const std::vector<FrameResult> windowed = runWith(window);
  int refined = 0;
  int keyframes = 0;
  double age_sum = 0.0;
  for (std::size_t i = 1; i < windowed.size(); ++i)
  {
    ASSERT_TRUE(windowed[i].ok()) << i << ": " << windowed[i].reason;
    EXPECT_EQ(frame_to_frame[i].window_status, WindowStatus::Off);
    // The keyframes are the new reference frames; the others are tracked against the last one.
    keyframes += windowed[i].reference_changed ? 1 : 0;
    EXPECT_EQ(windowed[i].window_status == WindowStatus::NotKeyframe, !windowed[i].reference_changed) << i;
    refined += windowed[i].window_status == WindowStatus::Refined ? 1 : 0;
    age_sum += windowed[i].track_age_mean;
    EXPECT_TRUE(windowed[i].motion_covariance.allFinite());
    EXPECT_GT(windowed[i].motion_covariance.determinant(), 0.0);
  }
  EXPECT_GE(keyframes, 25);
  EXPECT_GE(refined, keyframes - 2);
  EXPECT_EQ(windowed.back().window_keyframes, window.window_size);
  EXPECT_GT(windowed.back().window_points, 20);
  // Tracks: the inliers have been matched through several frames (2 = only the last pair). Without
  // rejoining (window/rejoin_tracks_px 0) the bookkeeping is the same with and without the window;
  // rejoining lost tracks makes them longer, the more so without the appearance check
  // (rejoin_max_shift_px); window/prefer_tracked (bucketing keeps the tracked matches first) too.
  auto meanAge = [](const std::vector<FrameResult>& results) {
    double sum = 0.0;
    for (std::size_t i = 1; i < results.size(); ++i)
      sum += results[i].track_age_mean;
    return sum / (results.size() - 1);
  };
  WindowParams not_rejoining = window;
  not_rejoining.rejoin_tracks_px = 0.0;
  WindowParams unchecked = window;
  unchecked.rejoin_max_shift_px = 100.0;
  WindowParams preferring = window;
  preferring.prefer_tracked = true;
  const double mean_age = age_sum / (windowed.size() - 1);
  const std::vector<FrameResult> without_rejoining = runWith(not_rejoining);
  const double mean_age_not_rejoining = meanAge(without_rejoining);
  const double mean_age_unchecked = meanAge(runWith(unchecked));
  const double mean_age_preferring = meanAge(runWith(preferring));
  std::cout << "mean track age of the inliers: frame-to-frame " << meanAge(frame_to_frame) << ", window "
            << mean_age << ", not rejoining " << mean_age_not_rejoining << ", rejoining without the appearance check "
            << mean_age_unchecked << ", with prefer_tracked " << mean_age_preferring << " frames\n";
  EXPECT_GT(mean_age_not_rejoining, 2.5);
  EXPECT_EQ(mean_age_not_rejoining, meanAge(frame_to_frame));
  EXPECT_GT(mean_age, mean_age_not_rejoining + 0.1);
  int rejoined = 0;
  for (std::size_t i = 1; i < windowed.size(); ++i)
  {
    rejoined += windowed[i].rejoined_tracks;
    EXPECT_EQ(frame_to_frame[i].rejoined_tracks, 0);
    EXPECT_EQ(without_rejoining[i].rejoined_tracks, 0);
  }
  std::cout << "rejoined tracks: " << rejoined << " over " << windowed.size() - 1 << " frames\n";
  EXPECT_GT(rejoined, 0);
  // window/outlier_median_factor: by default (8) the window drops observations and says so; 0, or
  // a window/outlier_min_points above every window's point count, keeps them all.
  WindowParams keeping = window;
  keeping.outlier_median_factor = 0.0;
  WindowParams dense_only = window;
  dense_only.outlier_min_points = 100000;
  const std::vector<FrameResult> with_keeping = runWith(keeping);
  const std::vector<FrameResult> with_dense_only = runWith(dense_only);
  int dropped = 0;
  int most_points = 0;
  for (std::size_t i = 1; i < windowed.size(); ++i)
  {
    dropped += windowed[i].window_rejected_observations;
    most_points = std::max(most_points, windowed[i].window_points);
    EXPECT_EQ(with_keeping[i].window_rejected_observations, 0);
    EXPECT_EQ(with_dense_only[i].window_rejected_observations, 0);
  }
  std::cout << "observations dropped by default: " << dropped << ", most window points " << most_points << "\n";
  EXPECT_GT(dropped, 0);
  EXPECT_GE(most_points, window.outlier_min_points);
  EXPECT_GT(mean_age_unchecked, mean_age + 0.1);
  EXPECT_GT(mean_age_preferring, mean_age + 0.5);
  // Accurate at the drive's end. Measured since the refiner's descent was mended (2026-12-24):
  // window 0.146 m, frame-to-frame 0.046 m over the 36 m (window 0.093 m since dropping
  // observations became the default, 2026-12-25, and 0.085 m with the tracks' patches scaled,
  // later that day); before it 0.131 and 0.307 m. On these 40 small frames either is within the
  // other's spread; which one is more accurate is measured on the benchmark drives (README, The
  // refiner's descent, Scaling a track's patch).
  WindowParams unscaled = window;
  unscaled.scale_track_patches = false;
  const std::vector<FrameResult> with_unscaled = runWith(unscaled);
  const double error_f2f = finalPositionError(frame_to_frame);
  const double error_window = finalPositionError(windowed);
  const double error_unscaled = finalPositionError(with_unscaled);
  const double path = drive().trajectory.path_length;
  std::cout << "final position error: frame-to-frame " << error_f2f << " m, window " << error_window
            << " m, unscaled patches " << error_unscaled << " m (path " << path << " m)\n";
  // The switch reaches the refinement of the tracks' observations (window/scale_track_patches).
  EXPECT_NE(error_unscaled, error_window);
  EXPECT_LT(error_window, 0.006 * path);
  EXPECT_LT(error_f2f, 0.012 * path);
}

/// Mean NEES (6 dof) of the frame-to-frame motions of @p results against the drive's ground truth,
/// computed as kitti_odometry's covariance check does.
double meanMotionNees(const SyntheticDrive& drive, const std::vector<FrameResult>& results)
{
  std::vector<Eigen::Isometry3d> motions;
  std::vector<Covariance6d> covariances;
  for (const FrameResult& result : results)
  {
    motions.push_back(result.motion);
    covariances.push_back(result.motion_covariance);
  }
  const std::vector<Eigen::Isometry3d> truth(drive.ground_truth.begin(), drive.ground_truth.begin() + results.size());
  return computeMotionNees(truth, motions, covariances, std::vector<bool>(results.size(), true)).mean;
}

TEST(SlidingWindowPipeline, CovarianceIsCalibratedOnCleanSyntheticImagesToo)
{
  // The calibration factor grows with the residual (covarianceCalibration): fitted on KITTI, whose
  // residuals are larger, it must not leave the covariance of the clean synthetic images 5-10
  // times too large, as a constant factor does. The benchmark drives of 300 frames read 4.3-12
  // (README, The refiner's descent); these first 60 frames of a street 2.0 (constant factor 28:
  // 0.54).
  const SyntheticDrive full_size(60, 1241, 376, &makeSyntheticTrajectory);
  auto run = [&full_size](double estimator_exponent, double window_exponent) {
    StereoOdometryParams params;
    params.estimator.covariance_residual_exponent = estimator_exponent;
    params.window.covariance_residual_exponent = window_exponent;
    StereoOdometry odometry(full_size.options.camera, params);
    std::vector<FrameResult> results;
    full_size.feed(odometry, 0, full_size.options.frames, &results);
    return meanMotionNees(full_size, results);
  };
  const StereoOdometryParams defaults;
  const double calibrated =
      run(defaults.estimator.covariance_residual_exponent, defaults.window.covariance_residual_exponent);
  const double constant_factor = run(0.0, 0.0);
  std::cout << "mean NEES of the motions: calibrated " << calibrated << ", constant factor " << constant_factor << "\n";
  EXPECT_GT(calibrated, 1.5);
  EXPECT_LT(calibrated, 12.0);
  EXPECT_GT(calibrated, 2.5 * constant_factor);
  EXPECT_LT(constant_factor, 1.5);
}

TEST(SlidingWindowPipeline, ExposureStepsAreMeasuredAndSwitchTheRefinementsCost)
{
  auto run = [](const std::vector<cv::Mat>& left, const std::vector<cv::Mat>& right, double gain_change_threshold) {
    StereoOdometryParams params;  // the defaults: window 8
    params.refinement.gain_change_threshold = gain_change_threshold;
    StereoOdometry odometry(drive().options.camera, params);
    std::vector<FrameResult> results;
    for (std::size_t i = 0; i < left.size(); ++i)
      results.push_back(odometry.process(left[i], right[i], drive().stamp(static_cast<int>(i))));
    return results;
  };
  const double threshold = RefinementParams().gain_change_threshold;
  const double never = std::numeric_limits<double>::max();
  // Without exposure steps (each image's own gain of +-3 %) no contrast change reaches the
  // threshold: the same poses as with the zero-mean SSD throughout.
  const std::vector<FrameResult> plain = run(drive().left, drive().right, threshold);
  const std::vector<FrameResult> plain_ssd = run(drive().left, drive().right, never);
  for (std::size_t i = 1; i < plain.size(); ++i)
  {
    ASSERT_TRUE(plain[i].ok()) << i << ": " << plain[i].reason;
    EXPECT_LT(std::abs(plain[i].exposure_change - 1.0), threshold) << i;
    EXPECT_TRUE(plain[i].pose.isApprox(plain_ssd[i].pose, 0.0)) << i;
  }

  // drive() again with the exposure scenario's brightness steps: each frame 0.7, 1.0 or 1.3 times
  // as bright.
  SyntheticSequenceOptions stepped = drive().options;
  stepped.photometric.exposure_step = 0.3;
  std::vector<cv::Mat> left(stepped.frames), right(stepped.frames);
  for (int i = 0; i < stepped.frames; ++i)
    renderSyntheticFrame(*drive().world, stepped, drive().trajectory, i, left[i], right[i]);
  const std::vector<FrameResult> switching = run(left, right, threshold);
  const std::vector<FrameResult> ssd = run(left, right, never);
  // exposure_change is the step between the frame and its reference keyframe.
  int reference = 0;
  int steps = 0;
  for (int i = 1; i < stepped.frames; ++i)
  {
    ASSERT_TRUE(switching[i].ok()) << i << ": " << switching[i].reason;
    ASSERT_TRUE(ssd[i].ok()) << i << ": " << ssd[i].reason;
    const double truth = frameExposure(stepped, i) / frameExposure(stepped, reference);
    EXPECT_NEAR(switching[i].exposure_change / truth, 1.0, 0.07) << i;  // the images' own gains
    steps += std::abs(truth - 1.0) > 0.2 ? 1 : 0;
    if (switching[i].reference_changed)
      reference = i;
  }
  EXPECT_GE(steps, 10);
  // Across the steps the refinement compares by cross-correlation: other positions, other poses.
  // (Which is more accurate is a benchmark on full-size drives, README "Exposure steps"; on this
  // small crop the two differ by a few cm either way.)
  EXPECT_FALSE(switching.back().pose.isApprox(ssd.back().pose, 1e-9));
  std::cout << "exposure steps on " << steps << " of " << stepped.frames - 1
            << " frames; final position error with cross-correlation across them " << finalPositionError(switching)
            << " m, with the zero-mean SSD throughout " << finalPositionError(ssd) << " m\n";
}

TEST(SlidingWindowPipeline, AWindowThatCannotBeSolvedKeepsTheFrameToFrameEstimate)
{
  WindowParams window;
  window.window_size = 1;
  const std::vector<FrameResult> frame_to_frame = runWith(window);
  window.window_size = 5;
  window.prefer_tracked = false;  // the frame-to-frame bucketing, so that the poses can be compared
  // Planted: no window has enough points; then every refinement is refused as too large.
  for (int plant = 0; plant < 2; ++plant)
  {
    WindowParams planted = window;
    if (plant == 0)
      planted.min_points = 1000000;
    else
      planted.max_correction_m = 1e-9;
    const std::vector<FrameResult> results = runWith(planted);
    const WindowStatus planted_status = plant == 0 ? WindowStatus::TooFewPoints : WindowStatus::TooLargeCorrection;
    for (std::size_t i = 1; i < results.size(); ++i)
    {
      ASSERT_TRUE(results[i].ok()) << i;
      const WindowStatus expected = results[i].reference_changed ? planted_status : WindowStatus::NotKeyframe;
      EXPECT_EQ(results[i].window_status, expected) << i << ": " << toString(results[i].window_status);
      EXPECT_EQ(results[i].window_reason.empty(), !results[i].reference_changed) << i;
      // The frame-to-frame pose, bit for bit: the fallback is exact.
      EXPECT_TRUE(results[i].pose.matrix() == frame_to_frame[i].pose.matrix()) << i;
      EXPECT_TRUE(results[i].motion_covariance == frame_to_frame[i].motion_covariance) << i;
    }
  }
}

TEST(SlidingWindowPipeline, SetPoseMovesTheWindowWithThePose)
{
  // A window of 8; halfway the pose is moved by a rigid transform: every later pose is the
  // undisturbed run's moved by the same transform (the window's keyframes and points move too).
  StereoOdometryParams params;
  params.window.window_size = 8;
  StereoOdometry plain(drive().options.camera, params);
  StereoOdometry moved(drive().options.camera, params);
  std::vector<FrameResult> plain_results;
  std::vector<FrameResult> moved_results;
  const int half = drive().options.frames / 2;
  drive().feed(plain, 0, drive().options.frames, &plain_results);
  drive().feed(moved, 0, half, &moved_results);
  const Eigen::Isometry3d shift = poseOf(3.0, -1.0, 20.0, 0.1, 0.5, -0.2);
  moved.setPose(shift * moved.pose());
  drive().feed(moved, half, drive().options.frames, &moved_results);
  // To rounding: the window is solved in its oldest keyframe's frame, so the world frame does not
  // enter it (measured: 4e-14 m, 5e-16 rad; in world coordinates it was 1.9 mm, 3.5e-5 rad).
  double worst_m = 0.0;
  double worst_rad = 0.0;
  for (int i = half; i < drive().options.frames; ++i)
  {
    const Eigen::Isometry3d expected = shift * plain_results[i].pose;
    worst_m = std::max(worst_m, (moved_results[i].pose.translation() - expected.translation()).norm());
    worst_rad = std::max(worst_rad, Eigen::AngleAxisd(moved_results[i].pose.linear().transpose() * expected.linear()).angle());
    EXPECT_EQ(moved_results[i].window_status, plain_results[i].window_status) << i;
  }
  std::cout << "after setPose: largest difference " << worst_m << " m, " << worst_rad << " rad\n";
  EXPECT_LT(worst_m, 1e-9);
  EXPECT_LT(worst_rad, 1e-9);
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
