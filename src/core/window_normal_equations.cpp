#include "msd_vo/core/window_normal_equations.h"

#include "msd_vo/core/se3.h"
#include "msd_vo/core/stereo_reprojection_cost.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <ceres/loss_function.h>

#include <cmath>

namespace msd_vo
{

WindowNormalEquations::WindowNormalEquations(const StereoCamera& camera,
                                             const std::vector<WindowObservation>& observations,
                                             const std::vector<bool>& used, int keyframes,
                                             const ceres::LossFunction* loss)
  : camera_(camera)
  , observations_(observations)
  , loss_(loss)
  , keyframes_(keyframes)
  , points_(static_cast<int>(used.size()))
{
  // Counting sort of the used observations by point.
  point_start_.assign(points_ + 1, 0);
  for (const WindowObservation& o : observations_)
  {
    if (used[o.point])
      ++point_start_[o.point + 1];
  }
  for (int p = 0; p < points_; ++p)
    point_start_[p + 1] += point_start_[p];
  order_.resize(point_start_[points_]);
  order_keyframe_.resize(order_.size());
  std::vector<int> next(point_start_.begin(), point_start_.end() - 1);
  for (int k = 0; k < static_cast<int>(observations_.size()); ++k)
  {
    if (!used[observations_[k].point])
      continue;
    order_keyframe_[next[observations_[k].point]] = observations_[k].keyframe;
    order_[next[observations_[k].point]++] = k;
  }
  const std::size_t n = observations_.size();
  residual_.resize(n);
  weight_.resize(n);
  pose_jacobian_.resize(n);
  point_jacobian_.resize(n);
  coupling_.resize(n);
  point_inverse_.resize(points_);
  point_gradient_.resize(points_);
}

bool WindowNormalEquations::cost(const Poses& poses, const Points& points, double* cost) const
{
  return evaluate(poses, points, nullptr, cost);
}

bool WindowNormalEquations::linearise(const Poses& poses, const Points& points)
{
  return evaluate(poses, points, this, &cost_);
}

bool WindowNormalEquations::evaluate(const Poses& poses, const Points& points, WindowNormalEquations* store,
                                     double* cost) const
{
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> cam_from_world(keyframes_);
  for (int f = 0; f < keyframes_; ++f)
    cam_from_world[f] = poses[f].inverse();
  double sum = 0.0;
  Eigen::Vector4d r;
  Eigen::Matrix<double, 4, 3> projection;
  for (int k : order_)
  {
    const WindowObservation& o = observations_[k];
    const Eigen::Isometry3d& t = cam_from_world[o.keyframe];
    const Eigen::Vector3d p = t * points[o.point];
    if (!camera_.stereoResidual(p, o.left, o.right, StereoReprojectionCost::kMinDepth, &r, &projection))
      return false;
    const double s = r.squaredNorm();
    double rho[3] = { s, 1.0, 0.0 };
    if (loss_ != nullptr)
      loss_->Evaluate(s, rho);
    sum += 0.5 * rho[0];
    if (store == nullptr)
      continue;
    // StereoReprojectionFactor at a zero correction: d X / d rho = -I, d X / d phi = [X]x.
    store->residual_[k] = r;
    store->weight_[k] = rho[1];
    store->pose_jacobian_[k].leftCols<3>() = -projection;
    store->pose_jacobian_[k].rightCols<3>().noalias() = projection * skew(p);
    store->point_jacobian_[k].noalias() = projection * t.linear();
    store->coupling_[k].noalias() = rho[1] * store->pose_jacobian_[k].transpose() * store->point_jacobian_[k];
  }
  *cost = sum;
  return std::isfinite(sum);
}

bool WindowNormalEquations::reduce(double damping)
{
  const int free = keyframes_ - 1;
  reduced_.setZero(6 * free, 6 * free);
  reduced_gradient_.setZero(6 * free);
  const double scale = 1.0 + damping;
  Eigen::VectorXd pose_diagonal = Eigen::VectorXd::Zero(6 * free);  // of the Gauss-Newton matrix
  for (int p = 0; p < points_; ++p)
  {
    const int begin = point_start_[p];
    const int end = point_start_[p + 1];
    if (begin == end)
      continue;
    Eigen::Matrix3d block = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (int i = begin; i < end; ++i)
    {
      const int k = order_[i];
      const double w = weight_[k];
      block.noalias() += w * point_jacobian_[k].transpose() * point_jacobian_[k];
      gradient.noalias() += w * point_jacobian_[k].transpose() * residual_[k];
      const int f = order_keyframe_[i] - 1;
      if (f < 0)
        continue;
      const Matrix6d information = w * pose_jacobian_[k].transpose() * pose_jacobian_[k];
      reduced_.block<6, 6>(6 * f, 6 * f) += information;
      pose_diagonal.segment<6>(6 * f) += information.diagonal();
      reduced_gradient_.segment<6>(6 * f).noalias() += w * pose_jacobian_[k].transpose() * residual_[k];
    }
    block.diagonal() *= scale;
    const Eigen::Matrix3d inverse = block.inverse();
    if (!inverse.allFinite())
      return false;
    point_inverse_[p] = inverse;
    point_gradient_[p] = gradient;
    const Eigen::Vector3d solved = inverse * gradient;
    for (int a = begin; a < end; ++a)
    {
      const int fa = order_keyframe_[a] - 1;
      if (fa < 0)
        continue;
      const Matrix63& coupling_a = coupling_[order_[a]];
      reduced_gradient_.segment<6>(6 * fa).noalias() -= coupling_a * solved;
      const Matrix63 wa = coupling_a * inverse;
      // The upper block triangle only (fb >= fa; in the diagonal blocks the lower half is
      // computed too, and overwritten by the mirror below).
      for (int b = begin; b < end; ++b)
      {
        const int fb = order_keyframe_[b] - 1;
        if (fb >= fa)
          reduced_.block<6, 6>(6 * fa, 6 * fb).noalias() -= wa * coupling_[order_[b]].transpose();
      }
    }
  }
  reduced_.triangularView<Eigen::StrictlyLower>() = reduced_.transpose();
  // Marquardt's damping of the pose blocks; a keyframe that sees no used point keeps its pose.
  for (int i = 0; i < 6 * free; ++i)
    reduced_(i, i) += pose_diagonal[i] > 0.0 ? damping * pose_diagonal[i] : 1.0;
  return reduced_.allFinite();
}

bool WindowNormalEquations::step(Eigen::VectorXd* pose_steps, Eigen::VectorXd* point_steps) const
{
  const int free = keyframes_ - 1;
  const Eigen::LLT<Eigen::MatrixXd> llt(reduced_);
  if (llt.info() != Eigen::Success)
    return false;
  pose_steps->setZero(6 * keyframes_);
  pose_steps->tail(6 * free) = -llt.solve(reduced_gradient_);
  point_steps->setZero(3 * points_);
  for (int p = 0; p < points_; ++p)
  {
    if (point_start_[p] == point_start_[p + 1])
      continue;
    Eigen::Vector3d right_side = point_gradient_[p];
    for (int i = point_start_[p]; i < point_start_[p + 1]; ++i)
    {
      const int k = order_[i];
      right_side.noalias() += coupling_[k].transpose() * pose_steps->segment<6>(6 * observations_[k].keyframe);
    }
    point_steps->segment<3>(3 * p) = -point_inverse_[p] * right_side;
  }
  return pose_steps->allFinite() && point_steps->allFinite();
}

double WindowNormalEquations::predictedDecrease(const Eigen::VectorXd& pose_steps,
                                                const Eigen::VectorXd& point_steps) const
{
  double decrease = 0.0;
  for (int k : order_)
  {
    const WindowObservation& o = observations_[k];
    const Eigen::Vector4d change = pose_jacobian_[k] * pose_steps.segment<6>(6 * o.keyframe) +
                                   point_jacobian_[k] * point_steps.segment<3>(3 * o.point);
    // 0.5 w (|r|^2 - |r + J d|^2)
    decrease -= weight_[k] * (residual_[k].dot(change) + 0.5 * change.squaredNorm());
  }
  return decrease;
}

}  // namespace msd_vo
