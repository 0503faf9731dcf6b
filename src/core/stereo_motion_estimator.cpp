#include "msd_vo/core/stereo_motion_estimator.h"

#include "msd_vo/core/covariance_calibration.h"
#include "msd_vo/core/parameter_check.h"
#include "msd_vo/core/se3.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace msd_vo
{

namespace
{

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// A sample whose draws are all degenerate this many times in a row is given up (counts as one iteration).
constexpr int kDrawsPerIteration = 10;

/// Smallest pivot (squared diagonal of the Cholesky factor) accepted, relative to the largest:
/// below it the motion is not observable from the points.
constexpr double kMinRelativePivot = 1e-12;

/// Tolerance on R^T R - I when checking that the prior is a rigid motion.
constexpr double kRotationTolerance = 1e-6;

bool isFinite(const StereoCorrespondence& c)
{
  return c.point_ref.allFinite() && c.left.allFinite() && c.right.allFinite();
}

/// Cholesky of J^T J with a conditioning check; false when (near) singular.
bool factorise(const Matrix6d& jtj, Eigen::LLT<Matrix6d>* llt)
{
  llt->compute(jtj);
  if (llt->info() != Eigen::Success)
  {
    return false;
  }
  const Vector6d pivots = llt->matrixLLT().diagonal().array().square();
  return pivots.minCoeff() > kMinRelativePivot * pivots.maxCoeff();
}

/**
 * Stereo residual of one correspondence and the distinct rows of its Jacobian w.r.t. [rho; phi].
 * Both images of a rectified pair share v, so the right v row equals the left v row and only
 * three rows (u left, v, u right) are returned. One division per point, shared by all terms.
 */
bool stereoResidual(const StereoCamera& camera, const StereoCorrespondence& c, const Eigen::Matrix3d& rotation,
                    const Eigen::Vector3d& translation, Eigen::Vector4d* residual, Vector6d* rows)
{
  const Eigen::Vector3d p = rotation * c.point_ref + translation;
  // Written as !(z >= min) so that a NaN depth is rejected too.
  if (!(p.z() >= StereoMotionEstimator::kMinDepth))
  {
    return false;
  }
  const double inv_z = 1.0 / p.z();
  const double x = p.x() * inv_z;
  const double y = p.y() * inv_z;
  const double x_right = (p.x() - camera.baseline) * inv_z;
  const double v = camera.fy * y + camera.cy;
  const Eigen::Vector4d r(camera.fx * x + camera.cx - c.left.x(), v - c.left.y(),
                          camera.fx * x_right + camera.cx - c.right.x(), v - c.right.y());
  if (!r.allFinite())
  {
    return false;
  }
  *residual = r;
  if (rows != nullptr)
  {
    // d proj / d X_cur times d X_cur / d [rho; phi] = [I, -[X_cur]_x], multiplied out.
    rows[0] << camera.fx * inv_z, 0.0, -camera.fx * x * inv_z, -camera.fx * x * y, camera.fx * (1.0 + x * x),
        -camera.fx * y;
    rows[1] << 0.0, camera.fy * inv_z, -camera.fy * y * inv_z, -camera.fy * (1.0 + y * y), camera.fy * x * y,
        camera.fy * x;
    rows[2] << camera.fx * inv_z, 0.0, -camera.fx * x_right * inv_z, -camera.fx * x_right * y,
        camera.fx * (1.0 + x_right * x), -camera.fx * y;
  }
  return true;
}

/**
 * The inlier test of RANSAC's hot loop (valid points x samples) on the column copy of the valid
 * correspondences: it compares e^2 z^2 with threshold^2 z^2, so the count needs no division, and
 * its plain loops over contiguous arrays are left to the compiler to vectorise.
 */
class InlierTest
{
public:
  InlierTest(const StereoCamera& camera, const Eigen::Isometry3d& cur_from_ref,
             const Eigen::Matrix<double, Eigen::Dynamic, 7>& columns, double threshold_px)
    : rotation_(cur_from_ref.linear())
    , translation_(cur_from_ref.translation())
    , fx_(camera.fx)
    , fy_(camera.fy)
    , fx_baseline_(camera.fx * camera.baseline)
    , threshold2_(threshold_px * threshold_px)
    , size_(static_cast<int>(columns.rows()))
  {
    for (int k = 0; k < 7; ++k)
    {
      column_[k] = columns.col(k).data();
    }
  }

  int size() const
  {
    return size_;
  }

  /// Whether row i is an inlier; sets its squared residual norm times z^2 and z^2.
  bool operator()(int i, double* scaled_error, double* z2) const
  {
    const double x = column_[0][i];
    const double y = column_[1][i];
    const double z = column_[2][i];
    const double px = rotation_(0, 0) * x + rotation_(0, 1) * y + rotation_(0, 2) * z + translation_(0);
    const double py = rotation_(1, 0) * x + rotation_(1, 1) * y + rotation_(1, 2) * z + translation_(1);
    const double pz = rotation_(2, 0) * x + rotation_(2, 1) * y + rotation_(2, 2) * z + translation_(2);
    const double fx_x = fx_ * px;
    const double fy_y = fy_ * py;
    const double du_left = fx_x + column_[3][i] * pz;
    const double dv_left = fy_y + column_[4][i] * pz;
    const double du_right = fx_x - fx_baseline_ + column_[5][i] * pz;
    const double dv_right = fy_y + column_[6][i] * pz;
    *scaled_error = du_left * du_left + dv_left * dv_left + du_right * du_right + dv_right * dv_right;
    *z2 = pz * pz;
    return (pz >= StereoMotionEstimator::kMinDepth) & (*scaled_error < threshold2_ * *z2);
  }

private:
  const Eigen::Matrix3d rotation_;
  const Eigen::Vector3d translation_;
  const double fx_;
  const double fy_;
  const double fx_baseline_;
  const double threshold2_;
  const int size_;
  const double* column_[7];
};

}  // namespace

constexpr double MotionEstimate::kUnknownVariance;
constexpr double StereoMotionEstimator::kMinDepth;

std::string EstimatorParams::validate() const
{
  ParameterCheck check;
  check.inRange("estimator/ransac_iterations", ransac_iterations, 1, 1000000)
      .inRange("estimator/ransac_min_iterations", ransac_min_iterations, 0, 1000000)
      .rule(ransac_confidence > 0.0 && ransac_confidence <= 1.0, "estimator/ransac_confidence", ransac_confidence,
            "must be in (0, 1]; 1 disables early termination")
      .inRange("estimator/min_sample_spread_px", min_sample_spread_px, 0.0, 1000.0)
      .inRangeAbove("estimator/inlier_threshold_px", inlier_threshold_px, 0.0, 100.0)
      .inRange("estimator/min_inliers", min_inliers, 3, 1000000)
      .inRange("estimator/max_iterations", max_iterations, 1, 1000)
      .inRangeAbove("estimator/convergence_step", convergence_step, 0.0, 1.0)
      .inRange("estimator/refinement_rounds", refinement_rounds, 1, 100)
      .inRangeAbove("estimator/huber_threshold_px", huber_threshold_px, 0.0, 100.0)
      .inRange("estimator/reference_noise_ratio", reference_noise_ratio, 0.0, 100.0)
      .inRangeAbove("estimator/covariance_scale", covariance_scale, 0.0, 1e6)
      .inRange("estimator/covariance_residual_exponent", covariance_residual_exponent, 0.0, 10.0)
      .inRangeAbove("estimator/max_point_information_share", max_point_information_share, 0.0, 1.0)
      .inRangeAbove("estimator/residual_std_floor_px", residual_std_floor_px, 0.0, 100.0);
  return check.message();
}

const char* toString(EstimateStatus status)
{
  switch (status)
  {
    case EstimateStatus::Ok:
      return "ok";
    case EstimateStatus::InvalidInput:
      return "invalid_input";
    case EstimateStatus::TooFewCorrespondences:
      return "too_few_correspondences";
    case EstimateStatus::RansacFailed:
      return "ransac_failed";
    case EstimateStatus::NotConverged:
      return "not_converged";
    case EstimateStatus::Unverifiable:
      return "unverifiable";
  }
  return "unknown";
}

Eigen::Isometry3d applyLeftPerturbation(const Eigen::Matrix<double, 6, 1>& delta,
                                        const Eigen::Isometry3d& cur_from_ref)
{
  const Eigen::Vector3d phi = delta.tail<3>();
  const double angle = phi.norm();
  const Eigen::Matrix3d rotation =
      angle > 0.0 ? Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  Eigen::Isometry3d result = Eigen::Isometry3d::Identity();
  result.linear() = rotation * cur_from_ref.linear();
  result.translation() = rotation * cur_from_ref.translation() + delta.head<3>();
  return result;
}

Eigen::Matrix<double, 6, 1> leftPerturbationBetween(const Eigen::Isometry3d& estimate,
                                                    const Eigen::Isometry3d& reference)
{
  const Eigen::Matrix3d rotation = estimate.linear() * reference.linear().transpose();
  const Eigen::AngleAxisd angle_axis(rotation);
  Vector6d delta;
  delta.tail<3>() = angle_axis.angle() * angle_axis.axis();
  delta.head<3>() = estimate.translation() - rotation * reference.translation();
  return delta;
}

StereoMotionEstimator::StereoMotionEstimator(const EstimatorParams& params) : params_(params), rng_(params.seed)
{
}

bool StereoMotionEstimator::residual(const StereoCamera& camera, const StereoCorrespondence& correspondence,
                                     const Eigen::Isometry3d& cur_from_ref, Eigen::Vector4d* residual,
                                     Eigen::Matrix<double, 4, 6>* jacobian)
{
  Vector6d rows[3];
  if (!stereoResidual(camera, correspondence, cur_from_ref.linear(), cur_from_ref.translation(), residual,
                      jacobian != nullptr ? rows : nullptr))
  {
    return false;
  }
  if (jacobian != nullptr)
  {
    jacobian->row(0) = rows[0].transpose();
    jacobian->row(1) = rows[1].transpose();
    jacobian->row(2) = rows[2].transpose();
    jacobian->row(3) = rows[1].transpose();
  }
  return true;
}

Eigen::Matrix3d StereoMotionEstimator::triangulationJacobian(const StereoCamera& camera, const Eigen::Vector3d& point)
{
  // Z = fx b / (u_left - u_right), X = (u_left - cx) Z / fx, Y = (v - cy) Z / fy, differentiated.
  const double z = point.z();
  const double dz = z * z / (camera.fx * camera.baseline);  // d Z / d u_right = -d Z / d u_left
  const double x_over_z = point.x() / z;
  const double y_over_z = point.y() / z;
  Eigen::Matrix3d g;
  g << z / camera.fx - x_over_z * dz, 0.0, x_over_z * dz,  //
      -y_over_z * dz, z / camera.fy, y_over_z * dz,         //
      -dz, 0.0, dz;
  return g;
}

StereoMotionEstimator::NormalEquations StereoMotionEstimator::accumulate(
    const StereoCamera& camera, const std::vector<StereoCorrespondence>& data, const int* indices, int count,
    const Eigen::Isometry3d& cur_from_ref, bool weighted, PointBlocks* blocks) const
{
  if (blocks != nullptr)
  {
    blocks->information.clear();
    blocks->index.clear();
  }
  const bool robust = weighted && params_.robust_final;
  const bool reference_noise = weighted && params_.reference_noise_ratio > 0.0;
  NormalEquations ne;
  ne.jtj.setZero();
  ne.jtr.setZero();
  const Eigen::Matrix3d rotation = cur_from_ref.linear();
  const Eigen::Vector3d translation = cur_from_ref.translation();
  Eigen::Vector4d r;
  Vector6d rows[3];
  const int size = static_cast<int>(data.size());
  for (int k = 0; k < count; ++k)
  {
    const int index = indices[k];
    if (index < 0 || index >= size || !stereoResidual(camera, data[index], rotation, translation, &r, rows))
    {
      continue;
    }
    const double raw_squared = r.squaredNorm();
    double squared = raw_squared;
    Matrix6d point_jtj;
    Vector6d point_jtr;
    if (reference_noise)
    {
      // The point's triangulation error reaches the residual through A = d r / d point_ref (the
      // first three Jacobian columns, d r / d X_cur, times R). Information (I + M M^T)^-1 with
      // M = ratio A G, by the Woodbury identity so that only a 3x3 SPD matrix is inverted.
      Eigen::Matrix<double, 4, 6> j;
      j << rows[0].transpose(), rows[1].transpose(), rows[2].transpose(), rows[1].transpose();
      const Eigen::Matrix<double, 4, 3> m = params_.reference_noise_ratio * j.leftCols<3>() * rotation *
                                            triangulationJacobian(camera, data[index].point_ref);
      const Eigen::Matrix3d inner = Eigen::Matrix3d::Identity() + m.transpose() * m;
      const Eigen::Matrix4d information = Eigen::Matrix4d::Identity() - m * inner.llt().solve(m.transpose());
      const Eigen::Matrix<double, 6, 4> jt_information = j.transpose() * information;
      squared = r.dot(information * r);
      point_jtj.noalias() = jt_information * j;
      point_jtr.noalias() = jt_information * r;
    }
    else
    {
      // The v row appears twice in J (left and right image), hence the factor 2 and r[1] + r[3].
      point_jtj.noalias() = rows[0] * rows[0].transpose() + 2.0 * rows[1] * rows[1].transpose() +
                            rows[2] * rows[2].transpose();
      point_jtr.noalias() = rows[0] * r[0] + rows[1] * (r[1] + r[3]) + rows[2] * r[2];
    }
    double weight = 1.0;
    if (robust)
    {
      // Huber on the (whitened) 4-vector norm: one weight per point keeps left and right together.
      const double norm = std::sqrt(squared);
      if (norm > params_.huber_threshold_px)
      {
        weight = params_.huber_threshold_px / norm;
      }
    }
    ne.jtj.noalias() += weight * point_jtj;
    ne.jtr.noalias() += weight * point_jtr;
    if (blocks != nullptr)
    {
      blocks->information.push_back(weight * point_jtj);
      blocks->index.push_back(index);
    }
    ne.squared_error += weight * squared;
    ne.raw_squared_error += raw_squared;
    ++ne.used;
  }
  return ne;
}

bool StereoMotionEstimator::gaussNewton(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                                        const int* indices, int count, bool weighted,
                                        Eigen::Isometry3d* cur_from_ref, int* iterations) const
{
  *iterations = 0;
  for (int it = 0; it < params_.max_iterations; ++it)
  {
    const NormalEquations ne = accumulate(camera, data, indices, count, *cur_from_ref, weighted);
    Eigen::LLT<Matrix6d> llt;
    if (ne.used < 3 || !factorise(ne.jtj, &llt))
    {
      return false;
    }
    const Vector6d delta = -llt.solve(ne.jtr);
    if (!delta.allFinite())
    {
      return false;
    }
    *cur_from_ref = applyLeftPerturbation(delta, *cur_from_ref);
    *iterations = it + 1;
    if (delta.norm() < params_.convergence_step)
    {
      return true;
    }
  }
  return false;
}

SubsetSolution StereoMotionEstimator::solveSubset(const StereoCamera& camera,
                                                  const std::vector<StereoCorrespondence>& data,
                                                  const std::vector<int>& indices,
                                                  const Eigen::Isometry3d& initial) const
{
  SubsetSolution solution;
  solution.cur_from_ref = initial;
  const int count = static_cast<int>(indices.size());
  solution.converged =
      gaussNewton(camera, data, indices.data(), count, false, &solution.cur_from_ref, &solution.iterations);
  const NormalEquations ne = accumulate(camera, data, indices.data(), count, solution.cur_from_ref, false);
  solution.normal_matrix = ne.jtj;
  solution.squared_error_px2 = ne.squared_error;
  solution.points_used = ne.used;
  return solution;
}

int StereoMotionEstimator::countInliers(const StereoCamera& camera, const Eigen::Isometry3d& cur_from_ref,
                                        double* squared_error) const
{
  const InlierTest test(camera, cur_from_ref, columns_, params_.inlier_threshold_px);
  const int size = test.size();
  double scaled = 0.0;
  double z2 = 0.0;
  // A floating-point count keeps each loop in one type, which the vectoriser needs; the error
  // loop (with a division) runs only for hypotheses that may become the best.
  if (squared_error == nullptr)
  {
    double count = 0.0;
    for (int i = 0; i < size; ++i)
    {
      count += test(i, &scaled, &z2) ? 1.0 : 0.0;
    }
    return static_cast<int>(count);
  }
  double count = 0.0;
  double error = 0.0;
  for (int i = 0; i < size; ++i)
  {
    const bool inside = test(i, &scaled, &z2);
    count += inside ? 1.0 : 0.0;
    error += inside ? scaled / z2 : 0.0;
  }
  *squared_error = error;
  return static_cast<int>(count);
}

void StereoMotionEstimator::selectInliers(const StereoCamera& camera, const Eigen::Isometry3d& cur_from_ref,
                                          std::vector<int>* inliers) const
{
  // The same test as countInliers(), so that the counted and the selected sets agree.
  const InlierTest test(camera, cur_from_ref, columns_, params_.inlier_threshold_px);
  const int size = test.size();
  inliers->clear();
  double scaled = 0.0;
  double z2 = 0.0;
  for (int i = 0; i < size; ++i)
  {
    if (test(i, &scaled, &z2))
    {
      inliers->push_back(valid_[i]);
    }
  }
}

MotionEstimate StereoMotionEstimator::estimateRotation(const StereoCamera& camera,
                                                       const std::vector<StereoCorrespondence>& data,
                                                       const std::vector<int>& candidates,
                                                       const Eigen::Isometry3d& start) const
{
  MotionEstimate result;
  result.covariance = MotionEstimate::kUnknownVariance * Matrix6d::Identity();
  result.cur_from_ref = start;
  const auto fail = [&result](EstimateStatus status, const std::string& reason) {
    result.status = status;
    result.reason = reason;
    return result;
  };
  // With the translation t held, a rotation phi moves a point as the left perturbation
  // delta = B phi, B = [[t]x; I] (the rotation about the reference origin, not the current one):
  // its normal equations are B^T H B, B^T g.
  const Eigen::Vector3d t = start.translation();
  Eigen::Matrix<double, 6, 3> b;
  b.topRows<3>() << 0.0, -t.z(), t.y(), t.z(), 0.0, -t.x(), -t.y(), t.x(), 0.0;
  b.bottomRows<3>().setIdentity();
  Eigen::Isometry3d motion = start;
  std::vector<int> inliers = candidates;
  NormalEquations ne;
  for (int round = 0; round < params_.refinement_rounds; ++round)
  {
    if (static_cast<int>(inliers.size()) < params_.min_inliers)
    {
      std::ostringstream reason;
      reason << "rotation alone: " << inliers.size() << " inliers, need " << params_.min_inliers;
      return fail(EstimateStatus::RansacFailed, reason.str());
    }
    bool converged = false;
    for (int it = 0; it < params_.max_iterations && !converged; ++it)
    {
      ne = accumulate(camera, data, inliers.data(), static_cast<int>(inliers.size()), motion, true);
      const Eigen::Matrix3d h = b.transpose() * ne.jtj * b;
      const Eigen::LLT<Eigen::Matrix3d> llt(h);
      if (ne.used < 3 || llt.info() != Eigen::Success)
        return fail(EstimateStatus::NotConverged, "rotation alone: singular normal equations");
      const Eigen::Vector3d phi = -llt.solve(b.transpose() * ne.jtr);
      if (!phi.allFinite())
        return fail(EstimateStatus::NotConverged, "rotation alone: non-finite step");
      const double angle = phi.norm();
      if (angle > 0.0)
        motion.linear() = Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix() * motion.linear();
      converged = angle < params_.convergence_step;
    }
    if (!converged)
      return fail(EstimateStatus::NotConverged, "rotation alone: Gauss-Newton did not converge");
    std::vector<int> next;
    Eigen::Vector4d r;
    for (int index : candidates)
    {
      if (residual(camera, data[index], motion, &r, nullptr) && r.norm() < params_.inlier_threshold_px)
        next.push_back(index);
    }
    if (next == inliers)
      break;
    inliers.swap(next);
  }
  ne = accumulate(camera, data, inliers.data(), static_cast<int>(inliers.size()), motion, true);
  const Eigen::Matrix3d h = b.transpose() * ne.jtj * b;
  const Eigen::LLT<Eigen::Matrix3d> llt(h);
  const double dof = 4.0 * ne.used - 3.0;
  if (ne.used < params_.min_inliers || llt.info() != Eigen::Success || !(dof > 0.0))
    return fail(EstimateStatus::RansacFailed, "rotation alone: too few inliers after re-selection");
  const Eigen::Matrix3d rotation_covariance =
      covarianceFactor(ne.squared_error, dof) * llt.solve(Eigen::Matrix3d::Identity());
  result.covariance.bottomRightCorner<3, 3>() = 0.5 * (rotation_covariance + rotation_covariance.transpose());
  if (!result.covariance.allFinite() || !motion.matrix().allFinite())
    return fail(EstimateStatus::NotConverged, "rotation alone: non-finite rotation or covariance");
  result.status = EstimateStatus::Ok;
  result.cur_from_ref = motion;
  result.inliers = inliers;
  result.rms_error_px = std::sqrt(ne.raw_squared_error / (4.0 * ne.used));
  return result;
}

double StereoMotionEstimator::covarianceFactor(double squared_error, double dof) const
{
  return calibratedResidualVariance(squared_error, dof, params_.residual_std_floor_px, params_.covariance_scale,
                                    params_.covariance_residual_exponent);
}

double StereoMotionEstimator::largestPointShare(const PointBlocks& blocks, const Matrix6d& total, int* point)
{
  // No library computes this diagnostic: it is the regression's leverage, per point and direction.
  *point = -1;
  const Eigen::LLT<Matrix6d> llt(total);
  if (llt.info() != Eigen::Success)
    return 1.0;
  const Matrix6d inverse = llt.solve(Matrix6d::Identity());
  const Eigen::TriangularView<const Matrix6d, Eigen::Lower> lower = llt.matrixL();
  double largest = 0.0;
  for (std::size_t i = 0; i < blocks.information.size(); ++i)
  {
    const Matrix6d& part = blocks.information[i];
    // trace(H^-1 H_i) bounds the largest eigenvalue from above: most inliers need no eigensolver.
    if ((inverse.cwiseProduct(part)).sum() <= largest)
      continue;
    // H^-1 H_i has the eigenvalues of the symmetric L^-1 H_i L^-T (H = L L^T).
    Matrix6d whitened = lower.solve(part);
    whitened = lower.solve(whitened.transpose()).transpose().eval();
    const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(0.5 * (whitened + whitened.transpose()),
                                                        Eigen::EigenvaluesOnly);
    if (eigen.eigenvalues()(5) > largest)
    {
      largest = eigen.eigenvalues()(5);
      *point = blocks.index[i];
    }
  }
  return largest;
}

bool StereoMotionEstimator::degenerateSample(const std::vector<StereoCorrespondence>& data, const int* sample) const
{
  const Eigen::Vector2d& a = data[sample[0]].left;
  const Eigen::Vector2d& b = data[sample[1]].left;
  const Eigen::Vector2d& c = data[sample[2]].left;
  const Eigen::Vector2d ab = b - a;
  const Eigen::Vector2d ac = c - a;
  const double twice_area = std::abs(ab.x() * ac.y() - ab.y() * ac.x());
  const double longest = std::max({ ab.norm(), ac.norm(), (c - b).norm() });
  // The smallest height of a triangle stands on its longest side; it is small both when two
  // points nearly coincide and when the three are nearly collinear.
  return !(longest > 0.0) || twice_area / longest < params_.min_sample_spread_px;
}

// Gauss-Newton on the motion, the disparity offset and every inlier point, eliminating the points
// with the Schur complement (each point couples only to itself and the global parameters): per
// iteration O(n) small blocks and one G x G solve. The offset is the 7th global parameter: it shifts
// every right-image u prediction; without estimate_disparity_offset it stays 0 and only the 6x6
// motion block is solved. With G = 8 the 8th is the right image's scale about cx
// (estimate_right_scale): the correction k moves a right u by k (u - cx) / cx. That solve is one
// Gauss-Newton step from the G = 7 solution (its motion, offset and refined points), for the
// scale and its information only.
template <int G>
bool StereoMotionEstimator::refineJointlyWith(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                                              const std::vector<int>& inliers, const CorrectionPrior& offset_prior,
                                              const CorrectionPrior& scale_prior, JointSolution* solution)
{
  static_assert(G == 7 || G == 8, "the motion, the offset and optionally the right image's scale");
  static_cast<void>(scale_prior);  // G == 7: unused
  constexpr bool one_step = G == 8;
  using MatrixG = Eigen::Matrix<double, G, G>;
  using VectorG = Eigen::Matrix<double, G, 1>;
  auto& joint_cross = [this]() -> auto& {
    if constexpr (G == 8)
      return joint_cross_scale_;
    else
      return joint_cross_;
  }();
  const int n = static_cast<int>(inliers.size());
  solution->iterations = 0;
  if (n < 3)
    return false;
  // one_step continues from the points of the solve before it (the same inliers).
  const bool restart = !one_step || static_cast<int>(joint_points_.size()) != n;
  joint_points_.resize(n);
  joint_point_inverse_.resize(n);
  joint_cross.resize(n);
  joint_point_gradient_.resize(n);
  for (int k = 0; k < n; ++k)
  {
    const StereoCorrespondence& c = data[inliers[k]];
    if (!c.ref_left.allFinite() || !c.ref_right.allFinite())
      return false;
    if (restart)
      joint_points_[k] = c.point_ref;
  }

  const bool with_offset = params_.estimate_disparity_offset;
  Eigen::Isometry3d motion = solution->cur_from_ref;
  double offset = one_step ? solution->offset : 0.0;
  double scale = 0.0;  // G == 8 only
  double variance = 1.0;  // of the residuals, for weighting the offset prior; updated every iteration
  Eigen::Vector4d r;
  Eigen::Matrix<double, 4, 3> j;
  for (int it = 0; it < params_.max_iterations; ++it)
  {
    MatrixG schur = MatrixG::Zero();
    VectorG gradient = VectorG::Zero();
    double error = 0.0;
    const Eigen::Matrix3d rotation = motion.linear();
    for (int k = 0; k < n; ++k)
    {
      const StereoCorrespondence& c = data[inliers[k]];
      const Eigen::Vector3d& x = joint_points_[k];
      Eigen::Matrix3d point_block;
      Eigen::Vector3d point_gradient;
      Eigen::Matrix<double, G, 3> cross = Eigen::Matrix<double, G, 3>::Zero();
      // Reference pair: the point and the offset (right u, residual row 2).
      if (!camera.stereoResidual(x, c.ref_left, c.ref_right, kMinDepth, &r, &j))
        return false;
      [[maybe_unused]] const double ref_lever = (c.ref_right.x() - camera.cx) / camera.cx;  // d r[2] / d scale
      if constexpr (G == 8)
        r[2] += offset + scale * ref_lever;
      else
        r[2] += offset;
      point_block.noalias() = j.transpose() * j;
      point_gradient.noalias() = j.transpose() * r;
      error += r.squaredNorm();
      schur(6, 6) += 1.0;
      gradient(6) += r[2];
      cross.row(6) += j.row(2);
      if constexpr (G == 8)
      {
        schur(6, 7) += ref_lever;
        schur(7, 6) += ref_lever;
        schur(7, 7) += ref_lever * ref_lever;
        gradient(7) += ref_lever * r[2];
        cross.row(7) += ref_lever * j.row(2);
      }
      // Current pair: y = R x + t; d y / d delta = [I, -[y]x], d y / d x = R.
      const Eigen::Vector3d y = motion * x;
      if (!camera.stereoResidual(y, c.left, c.right, kMinDepth, &r, &j))
        return false;
      [[maybe_unused]] const double cur_lever = (c.right.x() - camera.cx) / camera.cx;
      if constexpr (G == 8)
        r[2] += offset + scale * cur_lever;
      else
        r[2] += offset;
      Eigen::Matrix<double, 4, G> j_global = Eigen::Matrix<double, 4, G>::Zero();
      j_global.template leftCols<3>() = j;
      j_global.template block<4, 3>(0, 3) = -j * skew(y);
      j_global(2, 6) = 1.0;
      if constexpr (G == 8)
        j_global(2, 7) = cur_lever;
      const Eigen::Matrix<double, 4, 3> j_point = j * rotation;
      point_block.noalias() += j_point.transpose() * j_point;
      point_gradient.noalias() += j_point.transpose() * r;
      error += r.squaredNorm();
      schur.noalias() += j_global.transpose() * j_global;
      gradient.noalias() += j_global.transpose() * r;
      cross.noalias() += j_global.transpose() * j_point;
      const Eigen::Matrix3d inverse = point_block.inverse();
      if (!inverse.allFinite())
        return false;
      schur.noalias() -= cross * inverse * cross.transpose();
      gradient.noalias() -= cross * (inverse * point_gradient);
      joint_point_inverse_[k] = inverse;
      joint_cross[k] = cross;
      joint_point_gradient_[k] = point_gradient;
    }
    // 8 residuals per point; 3 unknowns per point, 6 for the motion, 1 for the offset (and 1 for
    // the scale).
    const double dof = 5.0 * n - (with_offset ? 7.0 : 6.0) - (G == 8 ? 1.0 : 0.0);
    variance = std::max(error / dof, params_.residual_std_floor_px * params_.residual_std_floor_px);
    VectorG delta = VectorG::Zero();
    if (with_offset)
    {
      // Prior from the earlier frames: the offset correction is offset_prior.mean_px with this
      // information [1/px^2], in the units of these unweighted normal equations (times the
      // residual variance).
      schur(6, 6) += offset_prior.information * variance;
      gradient(6) += offset_prior.information * variance * (offset - offset_prior.mean_px);
      if constexpr (G == 8)
      {
        schur(7, 7) += scale_prior.information * variance;
        gradient(7) += scale_prior.information * variance * (scale - scale_prior.mean_px);
      }
      const Eigen::LLT<MatrixG> llt(schur);
      if (llt.info() != Eigen::Success)
        return false;
      delta = -llt.solve(gradient);
    }
    else
    {
      Eigen::LLT<Matrix6d> llt;
      if (!factorise(schur.template topLeftCorner<6, 6>(), &llt))
        return false;
      delta.template head<6>() = -llt.solve(gradient.template head<6>());
    }
    if (!delta.allFinite())
      return false;
    for (int k = 0; k < n; ++k)
    {
      joint_points_[k] -= joint_point_inverse_[k] * (joint_point_gradient_[k] + joint_cross[k].transpose() * delta);
    }
    motion = applyLeftPerturbation(delta.template head<6>(), motion);
    offset += delta(6);
    if constexpr (G == 8)
      scale += delta(7);
    solution->iterations = it + 1;
    if (one_step || delta.norm() < params_.convergence_step)
    {
      // The motion's information with the offset marginalised out, and the offset's own (G = 8:
      // only the scale's) information from this frame alone (priors removed).
      solution->scale_information = 0.0;
      if (with_offset)
      {
        if constexpr (G == 8)
        {
          // The scale's, with the motion and the offset marginalised out.
          schur(6, 6) -= offset_prior.information * variance;
          schur(7, 7) -= scale_prior.information * variance;
          const Eigen::Matrix<double, 6, 2> coupling = schur.template topRightCorner<6, 2>();
          Eigen::LLT<Matrix6d> motion_block;
          double scale_marginal = 0.0;
          if (factorise(schur.template topLeftCorner<6, 6>(), &motion_block))
          {
            const Eigen::Matrix2d b = schur.template bottomRightCorner<2, 2>() - coupling.transpose() * motion_block.solve(coupling);
            if (b(0, 0) > 0.0)
              scale_marginal = b(1, 1) - b(0, 1) * b(1, 0) / b(0, 0);
          }
          solution->scale_information = std::max(0.0, scale_marginal) / variance;
        }
        else
        {
          // The motion is known better thanks to the prior on the offset: marginalise with it.
          solution->information = schur.template topLeftCorner<6, 6>() - schur.template topRightCorner<6, 1>() *
                                                                             schur.template bottomLeftCorner<1, 6>() / schur(6, 6);
          schur(6, 6) -= offset_prior.information * variance;
          const Vector6d coupling = schur.template topRightCorner<6, 1>();
          Eigen::LLT<Matrix6d> motion_block;
          const double marginal = factorise(schur.template topLeftCorner<6, 6>(), &motion_block) ?
                                      schur(6, 6) - coupling.dot(motion_block.solve(coupling)) :
                                      0.0;
          solution->offset_information = std::max(0.0, marginal) / variance;
        }
      }
      else
      {
        solution->information = schur.template topLeftCorner<6, 6>();
        solution->offset_information = 0.0;
      }
      solution->cur_from_ref = motion;
      solution->offset = offset;
      solution->scale = scale;
      solution->squared_error = error;
      solution->dof = dof;
      return true;
    }
  }
  return false;
}

bool StereoMotionEstimator::refineJointly(const StereoCamera& camera, const std::vector<StereoCorrespondence>& data,
                                          const std::vector<int>& inliers, const CorrectionPrior& offset_prior,
                                          const CorrectionPrior& scale_prior, JointSolution* solution)
{
  // The motion with the scale correction the observations carry (what the caller applies), so that
  // a correction the caller does not apply does not enter the motion either ...
  if (!refineJointlyWith<7>(camera, data, inliers, offset_prior, scale_prior, solution))
    return false;
  if (!params_.estimate_disparity_offset || !params_.estimate_right_scale)
    return true;  // solution->scale and scale_information are 0
  // ... and the scale, for the caller to learn, from the same data with it as an unknown too: one
  // Gauss-Newton step from that solution (the scale enters the residuals linearly), of which only
  // the scale and its information are used.
  JointSolution with_scale;
  with_scale.cur_from_ref = solution->cur_from_ref;
  with_scale.offset = solution->offset;
  if (refineJointlyWith<8>(camera, data, inliers, offset_prior, scale_prior, &with_scale))
  {
    solution->scale = with_scale.scale;
    solution->scale_information = with_scale.scale_information;
  }
  return true;
}

MotionEstimate StereoMotionEstimator::estimate(const StereoCamera& camera,
                                               const std::vector<StereoCorrespondence>& data,
                                               const Eigen::Isometry3d& prior, const CorrectionPrior& offset_prior,
                                               const CorrectionPrior& scale_prior)
{
  MotionEstimate result;
  result.covariance = MotionEstimate::kUnknownVariance * Matrix6d::Identity();
  const bool prior_finite = prior.matrix().allFinite();
  result.cur_from_ref = prior_finite ? prior : Eigen::Isometry3d::Identity();
  auto fail = [&result](EstimateStatus status, const std::string& reason) {
    result.status = status;
    result.reason = reason;
    return result;
  };

  std::string why = params_.validate();
  if (!why.empty())
  {
    return fail(EstimateStatus::InvalidInput, "estimator parameters: " + why);
  }
  why = camera.validate();
  if (!why.empty())
  {
    return fail(EstimateStatus::InvalidInput, why);
  }
  if (!prior_finite ||
      !(((prior.linear().transpose() * prior.linear()) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <
        kRotationTolerance))
  {
    return fail(EstimateStatus::InvalidInput, "the prior motion is not a finite rigid transform");
  }

  valid_.clear();
  for (int i = 0; i < static_cast<int>(data.size()); ++i)
  {
    if (isFinite(data[i]))
    {
      valid_.push_back(i);
    }
  }
  const int valid = static_cast<int>(valid_.size());
  result.valid_correspondences = valid;
  // Observations stored as (c - u) so that the inlier test is one multiply-add per coordinate.
  columns_.resize(valid, 7);
  for (int i = 0; i < valid; ++i)
  {
    const StereoCorrespondence& c = data[valid_[i]];
    columns_.row(i) << c.point_ref.x(), c.point_ref.y(), c.point_ref.z(), camera.cx - c.left.x(),
        camera.cy - c.left.y(), camera.cx - c.right.x(), camera.cy - c.right.y();
  }
  const int needed = std::max(3, params_.min_inliers);
  if (valid < needed)
  {
    std::ostringstream reason;
    reason << "only " << valid << " of " << data.size() << " correspondences are finite, " << needed
           << " needed (min_inliers)";
    return fail(EstimateStatus::TooFewCorrespondences, reason.str());
  }

  // Re-seeded here so that a frame's result depends on its own input only.
  rng_.seed(params_.seed);
  int best_count = 0;
  double best_error = std::numeric_limits<double>::infinity();
  Eigen::Isometry3d best_motion = result.cur_from_ref;
  int degenerate_iterations = 0;
  int failed_solves = 0;
  long long adaptive_limit = params_.ransac_iterations;
  int iteration = 0;
  for (; iteration < params_.ransac_iterations &&
         (iteration < params_.ransac_min_iterations || iteration < adaptive_limit);
       ++iteration)
  {
    // Three distinct positions in valid_ without rejection: draw from shrinking ranges and step
    // over the positions already taken.
    int sample[3];
    bool found = false;
    for (int draw = 0; draw < kDrawsPerIteration && !found; ++draw)
    {
      const int a = std::uniform_int_distribution<int>(0, valid - 1)(rng_);
      int b = std::uniform_int_distribution<int>(0, valid - 2)(rng_);
      int c = std::uniform_int_distribution<int>(0, valid - 3)(rng_);
      if (b >= a)
      {
        ++b;
      }
      const int low = std::min(a, b);
      const int high = std::max(a, b);
      if (c >= low)
      {
        ++c;
      }
      if (c >= high)
      {
        ++c;
      }
      sample[0] = valid_[a];
      sample[1] = valid_[b];
      sample[2] = valid_[c];
      found = !degenerateSample(data, sample);
    }
    if (!found)
    {
      ++degenerate_iterations;
      continue;
    }
    Eigen::Isometry3d motion = result.cur_from_ref;
    int iterations = 0;
    if (!gaussNewton(camera, data, sample, 3, false, &motion, &iterations))
    {
      motion = Eigen::Isometry3d::Identity();
      if (!gaussNewton(camera, data, sample, 3, false, &motion, &iterations))
      {
        ++failed_solves;
        continue;
      }
    }
    const int count = countInliers(camera, motion, nullptr);
    if (count == 0 || count < best_count)
    {
      continue;
    }
    double error = 0.0;
    countInliers(camera, motion, &error);
    if (count > best_count || error < best_error)
    {
      best_count = count;
      best_error = error;
      best_motion = motion;
      if (params_.ransac_confidence < 1.0)
      {
        // Standard adaptive RANSAC: samples needed so that one is all-inlier with the given confidence.
        const double all_inlier = std::pow(static_cast<double>(count) / valid, 3);
        if (all_inlier >= 1.0)
        {
          adaptive_limit = 0;
        }
        else if (all_inlier > 0.0)
        {
          const double samples = std::log(1.0 - params_.ransac_confidence) / std::log(1.0 - all_inlier);
          adaptive_limit =
              static_cast<long long>(std::min(std::ceil(samples), static_cast<double>(params_.ransac_iterations)));
        }
      }
    }
  }
  result.ransac_iterations_run = iteration;

  std::vector<int> inliers;
  if (best_count > 0)
  {
    selectInliers(camera, best_motion, &inliers);
  }
  if (best_count < params_.min_inliers)
  {
    std::ostringstream reason;
    if (degenerate_iterations == iteration)
    {
      reason << "all " << iteration << " RANSAC samples were degenerate (left image points closer than "
             << params_.min_sample_spread_px << " px to the line through the others)";
    }
    else
    {
      reason << "best of " << iteration << " RANSAC samples has " << best_count << " inliers below "
             << params_.inlier_threshold_px << " px, fewer than min_inliers = " << params_.min_inliers << " ("
             << degenerate_iterations << " degenerate samples, " << failed_solves << " failed solves, "
             << valid << " finite correspondences)";
    }
    result.inliers = inliers;
    return fail(EstimateStatus::RansacFailed, reason.str());
  }

  Eigen::Isometry3d motion = best_motion;
  std::vector<int> next;
  next.reserve(inliers.size());
  for (int round = 0; round < params_.refinement_rounds; ++round)
  {
    int iterations = 0;
    const bool converged =
        gaussNewton(camera, data, inliers.data(), static_cast<int>(inliers.size()), true, &motion, &iterations);
    result.gauss_newton_iterations += iterations;
    if (!converged)
    {
      std::ostringstream reason;
      reason << "Gauss-Newton on " << inliers.size() << " inliers did not converge in " << params_.max_iterations
             << " iterations or its normal equations are singular (refinement round " << round + 1 << ")";
      result.inliers = inliers;
      return fail(EstimateStatus::NotConverged, reason.str());
    }
    if (round + 1 == params_.refinement_rounds)
    {
      break;
    }
    selectInliers(camera, motion, &next);
    if (next == inliers || static_cast<int>(next.size()) < params_.min_inliers)
    {
      break;
    }
    inliers.swap(next);
  }

  // The final solve's set, less any point the last step moved behind the camera.
  Eigen::Vector4d r;
  inliers.erase(std::remove_if(inliers.begin(), inliers.end(),
                               [&](int index) { return !residual(camera, data[index], motion, &r, nullptr); }),
                inliers.end());
  const NormalEquations ne =
      accumulate(camera, data, inliers.data(), static_cast<int>(inliers.size()), motion, true,
                 params_.max_point_information_share < 1.0 ? &point_blocks_ : nullptr);
  result.inliers = inliers;
  if (ne.used < 3)
  {
    return fail(EstimateStatus::NotConverged, "fewer than 3 inliers left in front of the camera after refinement");
  }

  // Sigma = scale * s^2 (J^T W J)^-1, s^2 = sum r^T W r / (4 n - 6) the variance of the current
  // observations (W = I unless reference_noise_ratio > 0; with robust_final the Huber weights
  // enter both, an approximation). With the joint refinement: the motion block of the inverse of
  // the full normal matrix, s^2 = sum r^2 / (5 n - 6) over all eight residuals of each point.
  Matrix6d information = ne.jtj;
  double squared_error = ne.squared_error;
  double dof = 4.0 * ne.used - 6.0;
  if (params_.joint_refinement)
  {
    JointSolution joint;
    joint.cur_from_ref = motion;
    if (refineJointly(camera, data, inliers, offset_prior, scale_prior, &joint))
    {
      motion = joint.cur_from_ref;
      information = joint.information;
      squared_error = joint.squared_error;
      dof = joint.dof;
      result.disparity_offset_px = joint.offset;
      result.disparity_offset_information = joint.offset_information;
      result.right_scale_px = joint.scale;
      result.right_scale_information = joint.scale_information;
    }
    result.gauss_newton_iterations += joint.iterations;
  }
  if (params_.max_point_information_share < 1.0)
  {
    // At the motion before the joint refinement, whose normal equations are at hand (it moves
    // the motion by far less than the share changes with).
    int point = -1;
    result.largest_point_share = largestPointShare(point_blocks_, ne.jtj, &point);
    if (result.largest_point_share > params_.max_point_information_share)
    {
      std::ostringstream reason;
      reason << "the motion rests on one point: it gives " << 100.0 * result.largest_point_share
             << " % of the information along one direction (estimator/max_point_information_share "
             << params_.max_point_information_share << "), so no other point can confirm it";
      if (point >= 0)
        reason << " (the point " << data[point].point_ref.z() << " m ahead at (" << data[point].left.x() << ", "
               << data[point].left.y() << ") px, of " << inliers.size() << " inliers)";
      reason << ": a moving object hiding the static scene?";
      result.dominant_point = point;
      return fail(EstimateStatus::Unverifiable, reason.str());
    }
  }
  Eigen::LLT<Matrix6d> normal;
  if (!factorise(information, &normal))
  {
    return fail(EstimateStatus::NotConverged, "the normal equations of the final solve are singular");
  }
  Matrix6d covariance = covarianceFactor(squared_error, dof) * normal.solve(Matrix6d::Identity());
  covariance = 0.5 * (covariance + covariance.transpose()).eval();
  const Eigen::LLT<Matrix6d> llt(covariance);
  const double rms = std::sqrt(ne.raw_squared_error / (4.0 * ne.used));
  if (!covariance.allFinite() || llt.info() != Eigen::Success || !motion.matrix().allFinite() ||
      !std::isfinite(rms))
  {
    return fail(EstimateStatus::NotConverged, "the final solve gave a non-finite motion or covariance");
  }

  result.status = EstimateStatus::Ok;
  result.reason.clear();
  result.cur_from_ref = motion;
  result.covariance = covariance;
  result.rms_error_px = rms;
  return result;
}

}  // namespace msd_vo
