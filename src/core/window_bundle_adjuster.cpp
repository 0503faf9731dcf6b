#include "msd_vo/core/window_bundle_adjuster.h"

#include "msd_vo/core/covariance_calibration.h"
#include "msd_vo/core/parameter_check.h"
#include "msd_vo/core/se3.h"
#include "msd_vo/core/stereo_reprojection_cost.h"
#include "msd_vo/core/window_normal_equations.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

namespace msd_vo
{

const char* toString(WindowStatus status)
{
  switch (status)
  {
    case WindowStatus::Off:
      return "off";
    case WindowStatus::NotKeyframe:
      return "not_keyframe";
    case WindowStatus::Refined:
      return "refined";
    case WindowStatus::TooFewPoints:
      return "too_few_points";
    case WindowStatus::NotFinite:
      return "not_finite";
    case WindowStatus::SolverFailed:
      return "solver_failed";
    case WindowStatus::NotConverged:
      return "not_converged";
    case WindowStatus::TooLargeCorrection:
      return "too_large_correction";
  }
  return "unknown";
}

std::string WindowParams::validate() const
{
  ParameterCheck check;
  check.inRange("window/window_size", window_size, 1, 100)
      .inRange("window/min_track_keyframes", min_track_keyframes, 2, 100)
      .rule(window_size == 1 || min_track_keyframes <= window_size, "window/min_track_keyframes",
            min_track_keyframes, "must be at most window/window_size")
      .rule(loss == "huber" || loss == "cauchy" || loss == "none", "window/loss", loss,
            "must be huber, cauchy or none")
      .inRange("window/outlier_threshold_px", outlier_threshold_px, 0.0, 1000.0)
      .inRange("window/outlier_median_factor", outlier_median_factor, 0.0, 1000.0)
      .inRange("window/outlier_min_points", outlier_min_points, 0, 1000000)
      .inRange("window/rejoin_tracks_px", rejoin_tracks_px, 0.0, 100.0)
      .inRange("window/rejoin_max_shift_px", rejoin_max_shift_px, 0.0, 100.0)
      .inRangeAbove("window/loss_scale_px", loss_scale_px, 0.0, 1000.0)
      .inRange("window/max_iterations", max_iterations, 1, 1000)
      .inRangeAbove("window/function_tolerance", function_tolerance, 0.0, 0.1)
      .rule(solver == "ceres" || solver == "own_schur", "window/solver", solver, "must be ceres or own_schur")
      .rule(linear_solver == "dense_schur" || linear_solver == "sparse_schur", "window/linear_solver", linear_solver,
            "must be dense_schur or sparse_schur")
      .inRange("window/min_points", min_points, 3, 1000000)
      .inRangeAbove("window/max_correction_m", max_correction_m, 0.0, 1000.0)
      .inRangeAbove("window/max_correction_deg", max_correction_deg, 0.0, 180.0)
      .inRangeAbove("window/covariance_scale", covariance_scale, 0.0, 1e6)
      .inRange("window/covariance_residual_exponent", covariance_residual_exponent, 0.0, 10.0);
  return check.message();
}

namespace
{

using Matrix6d = Eigen::Matrix<double, 6, 6>;

WindowSolution failed(WindowSolution solution, WindowStatus status, const std::string& reason)
{
  solution.status = status;
  solution.reason = reason;
  return solution;
}

bool finiteProblem(const WindowProblem& problem)
{
  for (const Eigen::Isometry3d& pose : problem.poses)
  {
    if (!pose.matrix().allFinite())
      return false;
  }
  for (const Eigen::Vector3d& point : problem.points)
  {
    if (!point.allFinite())
      return false;
  }
  for (const WindowObservation& o : problem.observations)
  {
    if (!o.left.allFinite() || !o.right.allFinite())
      return false;
  }
  return true;
}


// The marginal covariance of the last motion from the reduced camera matrix at the solution (the
// points eliminated, each coupling only to the keyframes that see it), inverted over the free
// keyframes. Hand-written: ceres::Covariance (SPARSE_QR over all parameters) cost twice the solve
// itself per keyframe.
// `equations` must hold the reduced camera system at (or within a converged step of) the solution.
bool motionCovariance(const WindowNormalEquations& equations, const WindowNormalEquations::Poses& poses,
                      Matrix6d* relative)
{
  const int keyframes = static_cast<int>(poses.size());
  const int free = keyframes - 1;  // keyframe 0 is fixed
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(equations.reducedMatrix());
  if (ldlt.info() != Eigen::Success)
    return false;
  // Only the columns of the two newest keyframes are needed.
  const int columns = free >= 2 ? 12 : 6;
  Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(6 * free, columns);
  unit.bottomRightCorner(columns, columns).setIdentity();
  const Eigen::MatrixXd solved = ldlt.solve(unit);
  if (!solved.allFinite())
    return false;
  const Matrix6d bb = solved.bottomRightCorner<6, 6>();
  Matrix6d aa = Matrix6d::Zero();
  Matrix6d ab = Matrix6d::Zero();
  if (free >= 2)
  {
    aa = solved.block<6, 6>(6 * (free - 2), 0);
    ab = solved.block<6, 6>(6 * (free - 2), 6);
  }
  // T_rel = T_prev^-1 T_new; perturbing T_prev Exp(a), T_new Exp(b): e_rel = b - Ad(T_rel^-1) a.
  const Matrix6d a = adjoint((poses[keyframes - 2].inverse() * poses[keyframes - 1]).inverse());
  *relative = bb - a * ab - ab.transpose() * a.transpose() + a * aa * a.transpose();
  *relative = 0.5 * (*relative + relative->transpose()).eval();
  return true;
}

/// What a minimiser returns: the state it reached and how it stopped.
struct Minimum
{
  WindowNormalEquations::Poses poses;
  WindowNormalEquations::Points points;
  WindowStatus status = WindowStatus::Refined;  // Refined: converged
  std::string reason;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool linearised_at_minimum = false;  // the normal equations passed in are linearised at poses, points
  /// Their reduced camera system serves the covariance: reduced at the minimum or one converged
  /// step before it, with a damping of at most kCovarianceDamping.
  bool reduced_for_covariance = false;
};

// A damping this small changes the covariance by less than 0.1 %.
constexpr double kCovarianceDamping = 1e-3;

// Ceres' Levenberg-Marquardt over a right correction of each pose (StereoReprojectionFactor).
Minimum minimiseWithCeres(const WindowParams& params, const StereoCamera& camera, const WindowProblem& problem,
                          const std::vector<bool>& used, ceres::LossFunction* loss)
{
  const int keyframes = static_cast<int>(problem.poses.size());
  const int points = static_cast<int>(problem.points.size());
  Minimum minimum;
  minimum.poses = problem.poses;
  minimum.points = problem.points;
  std::vector<double> corrections(6 * keyframes, 0.0);
  std::vector<double> coordinates(3 * points);
  for (int i = 0; i < points; ++i)
  {
    for (int k = 0; k < 3; ++k)
      coordinates[3 * i + k] = problem.points[i][k];
  }
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> cam_from_world(keyframes);
  for (int f = 0; f < keyframes; ++f)
    cam_from_world[f] = problem.poses[f].inverse();

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ba(problem_options);
  for (const WindowObservation& o : problem.observations)
  {
    if (!used[o.point])
      continue;
    ceres::CostFunction* cost = new StereoReprojectionFactor(camera, cam_from_world[o.keyframe], o.left, o.right);
    ba.AddResidualBlock(cost, loss, &corrections[6 * o.keyframe], &coordinates[3 * o.point]);
  }
  ba.SetParameterBlockConstant(&corrections[0]);

  ceres::Solver::Options options;
  options.linear_solver_type = params.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  options.max_num_iterations = params.max_iterations;
  options.function_tolerance = params.function_tolerance;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &ba, &summary);
  // Ceres records no iteration for the step that ends on a tolerance; its iteration 0 (the start)
  // stands in for it, so that this counts the steps computed, as the own solver does.
  minimum.iterations = static_cast<int>(summary.iterations.size());
  minimum.initial_cost = summary.initial_cost;
  minimum.final_cost = summary.final_cost;
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE ||
      !summary.IsSolutionUsable())
  {
    minimum.status = WindowStatus::SolverFailed;
    minimum.reason = "Ceres: " + summary.message;
    return minimum;
  }
  if (summary.termination_type == ceres::NO_CONVERGENCE)
    minimum.status = WindowStatus::NotConverged;
  for (int f = 1; f < keyframes; ++f)
    minimum.poses[f] = applyRightCorrection(problem.poses[f], &corrections[6 * f]);
  for (int i = 0; i < points; ++i)
    minimum.points[i] = Eigen::Vector3d(coordinates[3 * i], coordinates[3 * i + 1], coordinates[3 * i + 2]);
  return minimum;
}

// msd_vo's own Levenberg-Marquardt on the reduced camera system (WindowParams::solver = own_schur).
// Hand-written because on windows of this size (8 keyframes, ~600 points, 3 steps) Ceres took 5.3-5.6
// times as long for the same minimum (README, Sliding window). Marquardt's diagonal damping,
// Nielsen's update of it; stops like Ceres: a relative cost decrease below function_tolerance, or a
// step below 1e-8 of the state. Unlike Ceres it keeps the last, converged step.
Minimum minimiseWithOwnSchur(const WindowParams& params, const WindowProblem& problem, const std::vector<bool>& used,
                             WindowNormalEquations& equations)
{
  const int keyframes = static_cast<int>(problem.poses.size());
  const int points = static_cast<int>(problem.points.size());
  Minimum minimum;
  minimum.poses = problem.poses;
  minimum.points = problem.points;
  if (!equations.linearise(minimum.poses, minimum.points))
  {
    minimum.status = WindowStatus::SolverFailed;
    minimum.reason = "the residuals cannot be evaluated at the start: a point behind a keyframe";
    return minimum;
  }
  minimum.initial_cost = equations.linearisedCost();
  minimum.final_cost = minimum.initial_cost;
  minimum.status = WindowStatus::NotConverged;
  double damping = 1e-4;  // Ceres' default initial trust region radius is 1e4
  double growth = 2.0;
  Eigen::VectorXd pose_steps;
  Eigen::VectorXd point_steps;
  WindowNormalEquations::Poses trial_poses(keyframes);
  WindowNormalEquations::Points trial_points(points);
  auto damp_more = [&damping, &growth]() {
    damping *= growth;
    growth *= 2.0;
  };
  while (minimum.iterations < params.max_iterations && minimum.final_cost > 0.0)
  {
    ++minimum.iterations;
    const double reduced_damping = damping;
    if (!equations.reduce(damping) || !equations.step(&pose_steps, &point_steps))
    {
      damp_more();
      continue;
    }
    double state = 0.0;
    for (int i = 0; i < points; ++i)
      state += used[i] ? minimum.points[i].squaredNorm() : 0.0;
    for (int f = 1; f < keyframes; ++f)
      state += minimum.poses[f].translation().squaredNorm();
    const double step = std::sqrt(pose_steps.squaredNorm() + point_steps.squaredNorm());
    if (step <= 1e-8 * (std::sqrt(state) + 1e-8))
    {
      minimum.status = WindowStatus::Refined;
      minimum.linearised_at_minimum = true;
      minimum.reduced_for_covariance = reduced_damping <= kCovarianceDamping;
      break;
    }
    trial_poses[0] = minimum.poses[0];
    for (int f = 1; f < keyframes; ++f)
      trial_poses[f] = applyRightCorrection(minimum.poses[f], &pose_steps[6 * f]);
    for (int i = 0; i < points; ++i)
      trial_points[i] = minimum.points[i] + point_steps.segment<3>(3 * i);
    double trial_cost = 0.0;
    const double predicted = equations.predictedDecrease(pose_steps, point_steps);
    if (!equations.cost(trial_poses, trial_points, &trial_cost) || !(trial_cost < minimum.final_cost) ||
        !(predicted > 0.0))
    {
      damp_more();  // the step is rejected
      continue;
    }
    const double decrease = minimum.final_cost - trial_cost;
    const double ratio = decrease / predicted;
    damping *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3));
    growth = 2.0;
    minimum.poses.swap(trial_poses);
    minimum.points.swap(trial_points);
    const bool converged = decrease <= params.function_tolerance * minimum.final_cost;
    minimum.final_cost = trial_cost;
    if (converged)
    {
      // Not linearised again: the covariance takes this step's reduced system (or, damped more than
      // kCovarianceDamping, one at the minimum).
      minimum.status = WindowStatus::Refined;
      minimum.reduced_for_covariance = reduced_damping <= kCovarianceDamping;
      break;
    }
    if (!equations.linearise(minimum.poses, minimum.points))
    {
      minimum.status = WindowStatus::SolverFailed;
      minimum.reason = "the residuals cannot be evaluated after a step";
      return minimum;
    }
  }
  if (minimum.final_cost == 0.0)
  {
    minimum.status = WindowStatus::Refined;
    minimum.linearised_at_minimum = true;
  }
  return minimum;
}

}  // namespace

WindowSolution WindowBundleAdjuster::solve(const StereoCamera& camera, const WindowProblem& input) const
{
  WindowSolution solution;
  solution.poses = input.poses;
  solution.points = input.points;
  const int keyframes = static_cast<int>(input.poses.size());
  const int points = static_cast<int>(input.points.size());
  if (keyframes < 2)
    return failed(solution, WindowStatus::TooFewPoints, "fewer than two keyframes in the window");
  if (!finiteProblem(input))
    return failed(solution, WindowStatus::NotFinite, "a pose, point or observation of the window is not finite");
  // Solved in the oldest keyframe's frame, so that the result does not depend on the world frame
  // (setPose() moves it rigidly). The frame's rotation is snapped onto SO(3) first: its inverse is
  // then its transpose, and the change of frame and back cannot drive the stored rotations off
  // SO(3) window after window (it once tripled their error every window; README, Sliding window).
  const Eigen::Isometry3d origin = orthonormalized(input.poses[0]);
  const Eigen::Isometry3d to_origin = origin.inverse();
  WindowProblem problem;
  problem.observations = input.observations;
  problem.poses.reserve(keyframes);
  for (const Eigen::Isometry3d& pose : input.poses)
    problem.poses.push_back(to_origin * pose);
  problem.points.reserve(points);
  for (const Eigen::Vector3d& point : input.points)
    problem.points.push_back(to_origin * point);

  // Every point needs two observations, the newest keyframe enough of them, the oldest (which holds
  // the gauge) at least one.
  std::vector<int> seen(points, 0);
  for (const WindowObservation& o : problem.observations)
  {
    if (o.point < 0 || o.point >= points || o.keyframe < 0 || o.keyframe >= keyframes)
      return failed(solution, WindowStatus::NotFinite, "an observation refers to no point or keyframe");
    ++seen[o.point];
  }
  std::vector<bool> used(points);
  for (int i = 0; i < points; ++i)
    used[i] = seen[i] >= 2;
  int newest_observations = 0;
  int oldest_observations = 0;
  int residual_blocks = 0;
  for (const WindowObservation& o : problem.observations)
  {
    if (!used[o.point])
      continue;
    ++residual_blocks;
    newest_observations += o.keyframe == keyframes - 1 ? 1 : 0;
    oldest_observations += o.keyframe == 0 ? 1 : 0;
  }
  const int used_points = static_cast<int>(std::count(used.begin(), used.end(), true));
  if (used_points < params_.min_points || newest_observations < params_.min_points)
  {
    std::ostringstream why;
    why << used_points << " points seen twice or more, " << newest_observations
        << " observations of the newest keyframe; window/min_points = " << params_.min_points;
    return failed(solution, WindowStatus::TooFewPoints, why.str());
  }
  if (oldest_observations == 0)
    return failed(solution, WindowStatus::TooFewPoints, "the oldest keyframe of the window sees none of its points");

  std::unique_ptr<ceres::LossFunction> loss;
  if (params_.loss == "huber")
    loss = std::make_unique<ceres::HuberLoss>(params_.loss_scale_px);
  else if (params_.loss == "cauchy")
    loss = std::make_unique<ceres::CauchyLoss>(params_.loss_scale_px);
  WindowNormalEquations equations(camera, problem.observations, used, keyframes, loss.get());
  const Minimum minimum = params_.solver == "ceres" ? minimiseWithCeres(params_, camera, problem, used, loss.get()) :
                                                      minimiseWithOwnSchur(params_, problem, used, equations);
  solution.iterations = minimum.iterations;
  const double residuals = 4.0 * residual_blocks;
  solution.initial_rms_px = std::sqrt(2.0 * minimum.initial_cost / residuals);
  solution.final_rms_px = std::sqrt(2.0 * minimum.final_cost / residuals);
  if (minimum.status == WindowStatus::SolverFailed)
    return failed(solution, WindowStatus::SolverFailed, minimum.reason);
  if (minimum.status == WindowStatus::NotConverged)
  {
    std::ostringstream why;
    why << "no convergence in window/max_iterations = " << params_.max_iterations << " iterations";
    return failed(solution, WindowStatus::NotConverged, why.str());
  }
  bool finite = std::isfinite(minimum.final_cost);
  for (const Eigen::Isometry3d& pose : minimum.poses)
    finite = finite && pose.matrix().allFinite();
  for (const Eigen::Vector3d& point : minimum.points)
    finite = finite && point.allFinite();
  if (!finite)
    return failed(solution, WindowStatus::NotFinite, "the solver returned a non-finite pose or point");

  const Eigen::Isometry3d correction = problem.poses[keyframes - 1].inverse() * minimum.poses[keyframes - 1];
  const double moved = correction.translation().norm();
  const double turned_deg = Eigen::AngleAxisd(correction.linear()).angle() * 180.0 / M_PI;
  if (moved > params_.max_correction_m || turned_deg > params_.max_correction_deg)
  {
    std::ostringstream why;
    why << "the newest keyframe would move " << moved << " m and turn " << turned_deg
        << " deg (window/max_correction_m = " << params_.max_correction_m
        << ", window/max_correction_deg = " << params_.max_correction_deg << ")";
    return failed(solution, WindowStatus::TooLargeCorrection, why.str());
  }

  if (params_.window_covariance)
  {
    Matrix6d relative;
    const bool reduced = minimum.reduced_for_covariance ||
                         ((minimum.linearised_at_minimum || equations.linearise(minimum.poses, minimum.points)) &&
                          equations.reduce(0.0));
    if (reduced && motionCovariance(equations, minimum.poses, &relative))
    {
      const double dof = std::max(1.0, residuals - 3.0 * used_points - 6.0 * (keyframes - 1));
      // The residual floor of the two-frame estimate's default (estimator/residual_std_floor_px).
      relative *= calibratedResidualVariance(2.0 * minimum.final_cost, dof, 0.05, params_.covariance_scale,
                                             params_.covariance_residual_exponent);
      const Eigen::LLT<Matrix6d> llt(relative);
      if (relative.allFinite() && llt.info() == Eigen::Success)
      {
        solution.motion_covariance = relative;
        solution.has_covariance = true;
      }
    }
  }

  // Back to the world frame; the fixed oldest keyframe keeps its pose exactly.
  for (int f = 1; f < keyframes; ++f)
    solution.poses[f] = origin * minimum.poses[f];
  for (int i = 0; i < points; ++i)
    solution.points[i] = origin * minimum.points[i];
  solution.status = WindowStatus::Refined;
  return solution;
}

}  // namespace msd_vo
