#include "msd_vo/eval/motion_nees.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace msd_vo
{

MotionNees computeMotionNees(const std::vector<Eigen::Isometry3d>& ground_truth,
                             const std::vector<Eigen::Isometry3d>& motions,
                             const std::vector<Eigen::Matrix<double, 6, 6>>& covariances, const std::vector<bool>& use)
{
  const std::size_t n = ground_truth.size();
  if (motions.size() != n || covariances.size() != n || use.size() != n)
    throw std::runtime_error("motion NEES: " + std::to_string(n) + " ground-truth poses but " +
                             std::to_string(motions.size()) + " motions, " + std::to_string(covariances.size()) +
                             " covariances and " + std::to_string(use.size()) + " flags");
  MotionNees result;
  std::vector<double> values;
  double squared_translation = 0.0;
  double squared_rotation = 0.0;
  for (std::size_t i = 1; i < n; ++i)
  {
    if (!use[i])
      continue;
    const Eigen::Isometry3d truth = ground_truth[i - 1].inverse() * ground_truth[i];
    const Eigen::Isometry3d error = motions[i].inverse() * truth;
    const Eigen::AngleAxisd rotation(error.linear());
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = error.translation();
    e.tail<3>() = rotation.angle() * rotation.axis();
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(covariances[i]);
    const Eigen::LLT<Eigen::Matrix3d> llt_t(covariances[i].topLeftCorner<3, 3>());
    const Eigen::LLT<Eigen::Matrix3d> llt_r(covariances[i].bottomRightCorner<3, 3>());
    if (llt.info() != Eigen::Success || llt_t.info() != Eigen::Success || llt_r.info() != Eigen::Success)
      throw std::runtime_error("motion NEES: the covariance of frame " + std::to_string(i) +
                               " is not positive definite");
    values.push_back(e.dot(llt.solve(e)));
    const Eigen::Vector3d et = e.head<3>();
    const Eigen::Vector3d er = e.tail<3>();
    result.mean_translation += et.dot(llt_t.solve(et));
    result.mean_rotation += er.dot(llt_r.solve(er));
    squared_translation += et.squaredNorm();
    squared_rotation += er.squaredNorm();
  }
  result.frames = values.size();
  if (values.empty())
    return result;
  const double count = static_cast<double>(values.size());
  for (double v : values)
    result.mean += v / count;
  result.mean_translation /= count;
  result.mean_rotation /= count;
  result.rms_translation_error = std::sqrt(squared_translation / count);
  result.rms_rotation_error = std::sqrt(squared_rotation / count);
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  result.median = values[values.size() / 2];
  return result;
}

namespace
{

std::vector<double> sampleTimes(const std::vector<double>& image_times, double period, double phase)
{
  std::vector<double> tau(image_times.size());
  for (std::size_t i = 0; i < image_times.size(); ++i)
    tau[i] = period * std::round((image_times[i] + phase) / period) - phase;
  return tau;
}

/// Sum of squared changes of the speed between consecutive poses when they are taken at @p times;
/// infinite when two poses share a time.
double speedRoughness(const std::vector<Eigen::Isometry3d>& poses, const std::vector<double>& times)
{
  double roughness = 0.0;
  double previous = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i)
  {
    const double dt = times[i] - times[i - 1];
    if (!(dt > 0.0))
      return std::numeric_limits<double>::infinity();
    const double speed = (poses[i].translation() - poses[i - 1].translation()).norm() / dt;
    if (i > 1)
      roughness += (speed - previous) * (speed - previous);
    previous = speed;
  }
  return roughness;
}

}  // namespace

RetimedGroundTruth retimeQuantisedGroundTruth(const std::vector<Eigen::Isometry3d>& ground_truth,
                                              const std::vector<double>& image_times, double sample_period)
{
  if (ground_truth.size() != image_times.size())
    throw std::runtime_error("ground-truth re-timing: " + std::to_string(ground_truth.size()) + " poses but " +
                             std::to_string(image_times.size()) + " image times");
  if (!(sample_period > 0.0))
    throw std::runtime_error("ground-truth re-timing: the sample period must be positive");
  RetimedGroundTruth result;
  result.poses = ground_truth;
  if (ground_truth.size() < 4)
    return result;
  result.roughness_before = speedRoughness(ground_truth, image_times);
  double best = std::numeric_limits<double>::infinity();
  const int steps = 100;
  for (int k = 0; k < steps; ++k)
  {
    const double phase = sample_period * k / steps;
    const double roughness = speedRoughness(ground_truth, sampleTimes(image_times, sample_period, phase));
    if (roughness < best)
    {
      best = roughness;
      result.phase = phase;
    }
  }
  result.roughness_after = best;
  if (!(best * 10.0 < result.roughness_before))
    return result;

  const std::vector<double> tau = sampleTimes(image_times, sample_period, result.phase);
  std::vector<Eigen::Isometry3d> resampled(ground_truth.size());
  std::size_t j = 0;
  for (std::size_t i = 0; i < image_times.size(); ++i)
  {
    // The segment [tau_j, tau_j+1] holding t_i (extrapolating at the two ends).
    while (j + 2 < tau.size() && tau[j + 1] < image_times[i])
      ++j;
    const double a = (image_times[i] - tau[j]) / (tau[j + 1] - tau[j]);
    const Eigen::Quaterniond q0(ground_truth[j].linear());
    const Eigen::Quaterniond q1(ground_truth[j + 1].linear());
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q0.slerp(a, q1).toRotationMatrix();
    pose.translation() = (1.0 - a) * ground_truth[j].translation() + a * ground_truth[j + 1].translation();
    resampled[i] = pose;
  }
  const Eigen::Isometry3d first_inverse = resampled.front().inverse();
  for (Eigen::Isometry3d& pose : resampled)
    pose = first_inverse * pose;
  result.poses = resampled;
  result.applied = true;
  return result;
}

}  // namespace msd_vo
