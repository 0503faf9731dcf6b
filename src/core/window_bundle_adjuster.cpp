#include "msd_vo/core/window_bundle_adjuster.h"

#include "msd_vo/core/parameter_check.h"
#include "msd_vo/core/se3.h"
#include "msd_vo/core/stereo_reprojection_cost.h"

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
      .rule(loss == "huber" || loss == "cauchy" || loss == "none", "window/loss", loss,
            "must be huber, cauchy or none")
      .inRange("window/outlier_threshold_px", outlier_threshold_px, 0.0, 1000.0)
      .inRangeAbove("window/loss_scale_px", loss_scale_px, 0.0, 1000.0)
      .inRange("window/max_iterations", max_iterations, 1, 1000)
      .inRangeAbove("window/function_tolerance", function_tolerance, 0.0, 0.1)
      .rule(linear_solver == "dense_schur" || linear_solver == "sparse_schur", "window/linear_solver", linear_solver,
            "must be dense_schur or sparse_schur")
      .inRange("window/min_points", min_points, 3, 1000000)
      .inRangeAbove("window/max_correction_m", max_correction_m, 0.0, 1000.0)
      .inRangeAbove("window/max_correction_deg", max_correction_deg, 0.0, 180.0)
      .inRangeAbove("window/covariance_scale", covariance_scale, 0.0, 1e6);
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


// The marginal covariance of the last motion, from the normal equations at the solution: the
// points eliminated by the Schur complement (each couples only to the keyframes that see it), the
// reduced camera matrix over the free keyframes inverted. Hand-written: ceres::Covariance
// (SPARSE_QR over all parameters) cost twice the solve itself per keyframe, and Ceres does not
// expose the reduced camera system its DENSE_SCHUR solver builds.
bool motionCovariance(const WindowProblem& problem, const std::vector<int>& seen, const std::vector<double>& corrections,
                      const std::vector<double>& coordinates, const ceres::LossFunction* loss,
                      const StereoCamera& camera, Matrix6d* relative)
{
  const int keyframes = static_cast<int>(problem.poses.size());
  const int points = static_cast<int>(problem.points.size());
  const int free = keyframes - 1;  // keyframe 0 is fixed
  Eigen::MatrixXd reduced = Eigen::MatrixXd::Zero(6 * free, 6 * free);
  std::vector<std::vector<int>> observations_of(points);
  for (int k = 0; k < static_cast<int>(problem.observations.size()); ++k)
  {
    if (seen[problem.observations[k].point] >= 2)
      observations_of[problem.observations[k].point].push_back(k);
  }
  std::vector<Eigen::Matrix<double, 6, 3>, Eigen::aligned_allocator<Eigen::Matrix<double, 6, 3>>> coupling;
  std::vector<int> coupled_pose;
  for (int p = 0; p < points; ++p)
  {
    if (observations_of[p].empty())
      continue;
    Eigen::Matrix3d point_block = Eigen::Matrix3d::Zero();
    coupling.clear();
    coupled_pose.clear();
    for (int k : observations_of[p])
    {
      const WindowObservation& o = problem.observations[k];
      const StereoReprojectionFactor factor(camera, problem.poses[o.keyframe].inverse(), o.left, o.right);
      const double* parameters[2] = { &corrections[6 * o.keyframe], &coordinates[3 * o.point] };
      Eigen::Vector4d r;
      Eigen::Matrix<double, 4, 6, Eigen::RowMajor> j_pose;
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> j_point;
      double* jacobians[2] = { j_pose.data(), j_point.data() };
      if (!factor.Evaluate(parameters, r.data(), jacobians))
        return false;
      // The robust loss as an iteratively reweighted least-squares weight rho'(|r|^2).
      double weight = 1.0;
      if (loss != nullptr)
      {
        double rho[3];
        loss->Evaluate(r.squaredNorm(), rho);
        weight = rho[1];
      }
      point_block += weight * j_point.transpose() * j_point;
      if (o.keyframe == 0)
        continue;
      const int f = o.keyframe - 1;
      reduced.block<6, 6>(6 * f, 6 * f) += weight * j_pose.transpose() * j_pose;
      coupling.push_back(weight * j_pose.transpose() * j_point);
      coupled_pose.push_back(f);
    }
    const Eigen::Matrix3d point_inverse = point_block.inverse();
    if (!point_inverse.allFinite())
      return false;
    for (std::size_t a = 0; a < coupling.size(); ++a)
    {
      for (std::size_t b = 0; b < coupling.size(); ++b)
        reduced.block<6, 6>(6 * coupled_pose[a], 6 * coupled_pose[b]) -= coupling[a] * point_inverse * coupling[b].transpose();
    }
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(reduced);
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
  const Eigen::Isometry3d prev_pose = applyRightCorrection(problem.poses[keyframes - 2], &corrections[6 * (keyframes - 2)]);
  const Eigen::Isometry3d new_pose = applyRightCorrection(problem.poses[keyframes - 1], &corrections[6 * (keyframes - 1)]);
  const Matrix6d a = adjoint((prev_pose.inverse() * new_pose).inverse());
  *relative = bb - a * ab - ab.transpose() * a.transpose() + a * aa * a.transpose();
  *relative = 0.5 * (*relative + relative->transpose()).eval();
  return true;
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
  // Solved in world coordinates. Solving in the oldest keyframe's frame (the same problem, and
  // setPose() would then move the result exactly rigidly) once made the solver stop converging:
  // the change of frame with Isometry3d::inverse() (a transpose) and back tripled the stored
  // rotations' distance from SO(3) every window (README, Sliding window). Orthonormalising the
  // oldest pose first fixes that; not switched over yet.
  const WindowProblem& problem = input;

  // Every point needs two observations, the newest keyframe enough of them.
  std::vector<int> seen(points, 0);
  int newest_observations = 0;
  for (const WindowObservation& o : problem.observations)
  {
    if (o.point < 0 || o.point >= points || o.keyframe < 0 || o.keyframe >= keyframes)
      return failed(solution, WindowStatus::NotFinite, "an observation refers to no point or keyframe");
    ++seen[o.point];
    newest_observations += o.keyframe == keyframes - 1 ? 1 : 0;
  }
  const int used_points = static_cast<int>(std::count_if(seen.begin(), seen.end(), [](int n) { return n >= 2; }));
  if (used_points < params_.min_points || newest_observations < params_.min_points)
  {
    std::ostringstream why;
    why << used_points << " points seen twice or more, " << newest_observations
        << " observations of the newest keyframe; window/min_points = " << params_.min_points;
    return failed(solution, WindowStatus::TooFewPoints, why.str());
  }

  // Parameter blocks: one pose correction per keyframe (0 at the start), the points.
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

  std::unique_ptr<ceres::LossFunction> loss;
  if (params_.loss == "huber")
    loss = std::make_unique<ceres::HuberLoss>(params_.loss_scale_px);
  else if (params_.loss == "cauchy")
    loss = std::make_unique<ceres::CauchyLoss>(params_.loss_scale_px);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ba(problem_options);
  int residual_blocks = 0;
  for (const WindowObservation& o : problem.observations)
  {
    if (seen[o.point] < 2)
      continue;
    ceres::CostFunction* cost = new StereoReprojectionFactor(camera, cam_from_world[o.keyframe], o.left, o.right);
    ba.AddResidualBlock(cost, loss.get(), &corrections[6 * o.keyframe], &coordinates[3 * o.point]);
    ++residual_blocks;
  }
  // The oldest keyframe holds the gauge: without an observation of its own it cannot.
  if (!ba.HasParameterBlock(&corrections[0]))
    return failed(solution, WindowStatus::TooFewPoints, "the oldest keyframe of the window sees none of its points");
  ba.SetParameterBlockConstant(&corrections[0]);

  ceres::Solver::Options options;
  options.linear_solver_type =
      params_.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  options.max_num_iterations = params_.max_iterations;
  options.function_tolerance = params_.function_tolerance;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &ba, &summary);
  solution.iterations = static_cast<int>(summary.iterations.size());
  const double residuals = 4.0 * residual_blocks;
  solution.initial_rms_px = std::sqrt(2.0 * summary.initial_cost / residuals);
  solution.final_rms_px = std::sqrt(2.0 * summary.final_cost / residuals);
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE ||
      !summary.IsSolutionUsable())
    return failed(solution, WindowStatus::SolverFailed, "Ceres: " + summary.message);
  if (summary.termination_type == ceres::NO_CONVERGENCE)
  {
    std::ostringstream why;
    why << "no convergence in window/max_iterations = " << params_.max_iterations << " iterations";
    return failed(solution, WindowStatus::NotConverged, why.str());
  }
  bool finite = std::isfinite(summary.final_cost);
  for (double c : corrections)
    finite = finite && std::isfinite(c);
  for (double c : coordinates)
    finite = finite && std::isfinite(c);
  if (!finite)
    return failed(solution, WindowStatus::NotFinite, "the solver returned a non-finite pose or point");

  const double* newest = &corrections[6 * (keyframes - 1)];
  const double moved = Eigen::Vector3d(newest[0], newest[1], newest[2]).norm();
  const double turned_deg = Eigen::Vector3d(newest[3], newest[4], newest[5]).norm() * 180.0 / M_PI;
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
    if (motionCovariance(problem, seen, corrections, coordinates, loss.get(), camera, &relative))
    {
      const double dof = std::max(1.0, residuals - 3.0 * used_points - 6.0 * (keyframes - 1));
      const double variance = std::max(2.0 * summary.final_cost / dof, 0.05 * 0.05);
      relative *= params_.covariance_scale * variance;
      const Eigen::LLT<Matrix6d> llt(relative);
      if (relative.allFinite() && llt.info() == Eigen::Success)
      {
        solution.motion_covariance = relative;
        solution.has_covariance = true;
      }
    }
  }

  // The fixed oldest keyframe keeps its pose exactly.
  for (int f = 1; f < keyframes; ++f)
    solution.poses[f] = applyRightCorrection(problem.poses[f], &corrections[6 * f]);
  for (int i = 0; i < points; ++i)
    solution.points[i] = Eigen::Vector3d(coordinates[3 * i], coordinates[3 * i + 1], coordinates[3 * i + 2]);
  solution.status = WindowStatus::Refined;
  return solution;
}

}  // namespace msd_vo
