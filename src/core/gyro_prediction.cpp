#include "msd_vo/core/gyro_prediction.h"

#include "msd_vo/core/parameter_check.h"
#include "msd_vo/core/se3.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{

namespace
{

constexpr double kRestartBackwards = 1.0;  // a stamp this far [s] before the newest: the IMU clock restarted
constexpr double kKeepSeconds = 10.0;      // samples older than this before the newest are dropped [s]
constexpr std::size_t kMaxSamples = 200000;  // and never more than this many (10 s at 20 kHz)

// SO(3) by hand: Eigen has the exponential and logarithm (AngleAxis) but not the right Jacobian,
// which the bias estimate needs (d Log(R(b)) / d b). Written after Forster et al., "On-Manifold
// Preintegration for Real-Time Visual-Inertial Odometry", IEEE T-RO 33(1), 2017, eq. 8 and 44.

Eigen::Quaterniond expMap(const Eigen::Vector3d& phi)
{
  const double angle = phi.norm();
  if (angle < 1e-12)
    return Eigen::Quaterniond(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle));
}

Eigen::Vector3d logMap(const Eigen::Quaterniond& q)
{
  const Eigen::AngleAxisd aa(q.normalized());
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& phi)
{
  const double angle = phi.norm();
  const Eigen::Matrix3d k = skew(phi);
  if (angle < 1e-6)
    return Eigen::Matrix3d::Identity() - 0.5 * k + k * k / 6.0;
  const double a2 = angle * angle;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(angle)) / a2 * k +
         (angle - std::sin(angle)) / (a2 * angle) * k * k;
}

std::string seconds(double s)
{
  std::ostringstream out;
  out.precision(3);
  out << s << " s";
  return out.str();
}

}  // namespace

const char* toString(PredictionSource source)
{
  switch (source)
  {
    case PredictionSource::None:
      return "none";
    case PredictionSource::ConstantVelocity:
      return "constant_velocity";
    case PredictionSource::Imu:
      return "imu";
  }
  return "unknown";
}

std::string ImuParams::validate() const
{
  ParameterCheck check;
  check.inRange("imu/time_offset", time_offset, -1.0, 1.0)
      .inRangeAbove("imu/max_gap", max_gap, 0.0, 1.0)
      .inRangeAbove("imu/max_rate", max_rate, 0.0, 1000.0)
      .inRange("imu/bias_adaptation", bias_adaptation, 0.0, 1.0)
      .inRange("imu/bias_min_inliers", bias_min_inliers, 0, 1000000)
      .inRangeAbove("imu/bias_max_residual", bias_max_residual, 0.0, 1.0)
      .inRangeAbove("imu/max_bias", max_bias, 0.0, 1.0);
  return check.message();
}

GyroIntegrator::GyroIntegrator(const ImuParams& params)
{
  setParams(params);
}

void GyroIntegrator::setParams(const ImuParams& params)
{
  const std::string bad = params.validate();
  if (!bad.empty())
    throw std::invalid_argument(bad);
  params_ = params;
}

void GyroIntegrator::setCameraFromImu(const Eigen::Quaterniond& camera_from_imu)
{
  camera_from_imu_ = camera_from_imu.normalized();
  has_camera_from_imu_ = true;
}

GyroSampleStatus GyroIntegrator::addSample(double stamp, const Eigen::Vector3d& rate)
{
  GyroSampleStatus status;
  std::ostringstream why;
  if (!std::isfinite(stamp))
  {
    status.reason = "stamp is not finite";
    return status;
  }
  if (!rate.allFinite())
  {
    status.reason = "angular rate is not finite (NaN or infinity)";
    return status;
  }
  if (rate.cwiseAbs().maxCoeff() > params_.max_rate)
  {
    why << "angular rate beyond the sensor range: (" << rate.x() << ", " << rate.y() << ", " << rate.z()
        << ") rad/s, imu/max_rate = " << params_.max_rate << " rad/s";
    status.reason = why.str();
    return status;
  }
  if (!samples_.empty())
  {
    const double newest = samples_.back().stamp;
    if (stamp == newest)
    {
      status.reason = "repeated stamp: " + seconds(stamp) + " is the previous sample's";
      return status;
    }
    if (stamp < newest && newest - stamp <= kRestartBackwards)
    {
      status.reason = "out of order: " + seconds(newest - stamp) + " before the newest sample";
      return status;
    }
    if (stamp < newest)
    {
      status.reason = "the IMU clock went back: by " + seconds(newest - stamp) + ", samples restarted";
      samples_.clear();
    }
    else if (stamp - newest > params_.max_gap)
    {
      status.reason = "gap of " + seconds(stamp - newest) + " since the previous sample (longer than imu/max_gap = " +
                      seconds(params_.max_gap) + "): not bridged";
    }
  }
  samples_.push_back({ stamp, rate });
  while (samples_.size() > 1 && (samples_[1].stamp < stamp - kKeepSeconds || samples_.size() > kMaxSamples))
    samples_.pop_front();
  status.accepted = true;
  return status;
}

std::string GyroIntegrator::integrate(double a, double b, Eigen::Quaterniond& rotation, Eigen::Matrix3d& bias_jacobian,
                                      int& count) const
{
  rotation.setIdentity();
  bias_jacobian.setZero();
  count = 0;
  if (samples_.empty())
    return "no gyro samples yet";
  const double first = samples_.front().stamp;
  const double last = samples_.back().stamp;
  if (last < b - params_.max_gap)
    return "the gyro samples stopped " + seconds(b - last) + " before the frame (bridged: at most imu/max_gap = " +
           seconds(params_.max_gap) + ")";
  if (first > a + params_.max_gap)
    return "the gyro samples start " + seconds(first - a) + " after the previous frame";

  // Between two samples the rate is linear in time; before the first and after the last sample the
  // end rate is held (for at most max_gap, checked above).
  const auto by_stamp = [](double t, const Sample& s) { return t < s.stamp; };
  const auto after_a = std::upper_bound(samples_.begin(), samples_.end(), a, by_stamp);
  const auto after_b = std::upper_bound(samples_.begin(), samples_.end(), b, by_stamp);
  // Every gap between samples that overlaps [a, b] must be bridgeable.
  auto from = after_a == samples_.begin() ? after_a : after_a - 1;
  auto to = after_b == samples_.end() ? after_b - 1 : after_b;
  for (auto s = from; s != to; ++s)
  {
    const double gap = (s + 1)->stamp - s->stamp;
    if (gap > params_.max_gap)
      return "gap of " + seconds(gap) + " in the gyro samples after " + seconds(s->stamp) +
             " (longer than imu/max_gap = " + seconds(params_.max_gap) + ")";
  }
  const auto rateAt = [&](double t) -> Eigen::Vector3d {
    if (t <= first)
      return samples_.front().rate;
    if (t >= last)
      return samples_.back().rate;
    const auto next = std::upper_bound(samples_.begin(), samples_.end(), t, by_stamp);
    const Sample& s0 = *(next - 1);
    const double w = (t - s0.stamp) / (next->stamp - s0.stamp);
    return (1.0 - w) * s0.rate + w * next->rate;
  };

  // Knots: a, every sample inside (a, b), b; each piece is integrated with its midpoint rate (the
  // mean of its end rates, as the rate is linear on it).
  double t = a;
  Eigen::Vector3d rate_t = rateAt(a);
  auto knot = after_a;
  while (t < b)
  {
    const bool inside = knot != samples_.end() && knot->stamp < b;
    const double next = inside ? knot->stamp : b;
    const Eigen::Vector3d rate_next = inside ? knot->rate : rateAt(b);
    const double dt = next - t;
    const Eigen::Vector3d phi = (0.5 * (rate_t + rate_next) - bias_) * dt;
    const Eigen::Quaterniond step = expMap(phi);
    // Forster et al. eq. 44 (right perturbation of the bias): J <- step^T J - Jr(phi) dt.
    bias_jacobian = step.conjugate().toRotationMatrix() * bias_jacobian - rightJacobian(phi) * dt;
    rotation = (rotation * step).normalized();
    if (inside)
    {
      ++knot;
      ++count;
    }
    t = next;
    rate_t = rate_next;
  }
  if (!rotation.coeffs().allFinite() || !bias_jacobian.allFinite())
    return "the integrated gyro rotation is not finite";
  return "";
}

GyroRotation GyroIntegrator::rotationBetween(double t0, double t1) const
{
  GyroRotation out;
  if (!has_camera_from_imu_)
  {
    out.reason = "the IMU's rotation into the camera frame is not known yet";
    return out;
  }
  if (!(t1 > t0))
  {
    out.reason = "the frame interval is empty";
    return out;
  }
  Eigen::Quaterniond imu_rotation;
  Eigen::Matrix3d jacobian;
  out.reason = integrate(t0 - params_.time_offset, t1 - params_.time_offset, imu_rotation, jacobian, out.samples);
  if (!out.reason.empty())
    return out;
  out.rotation = (camera_from_imu_ * imu_rotation * camera_from_imu_.conjugate()).normalized();
  out.valid = true;
  return out;
}

bool GyroIntegrator::updateBias(double t0, double t1, const Eigen::Quaterniond& visual)
{
  if (!has_camera_from_imu_ || params_.bias_adaptation <= 0.0 || !(t1 > t0))
    return false;
  Eigen::Quaterniond imu_rotation;
  Eigen::Matrix3d jacobian;
  int count = 0;
  if (!integrate(t0 - params_.time_offset, t1 - params_.time_offset, imu_rotation, jacobian, count).empty())
    return false;
  // The visual rotation in the IMU frame; to first order it is imu_rotation * Exp(J * (b_true - b)).
  const Eigen::Quaterniond visual_imu = camera_from_imu_.conjugate() * visual.normalized() * camera_from_imu_;
  const Eigen::Vector3d residual = logMap(imu_rotation.conjugate() * visual_imu);
  if (!residual.allFinite() || residual.norm() > params_.bias_max_residual)
    return false;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(jacobian);
  if (!lu.isInvertible())
    return false;
  const Eigen::Vector3d correction = lu.solve(residual);
  if (!correction.allFinite())
    return false;
  // A running mean of the per-frame observations for the first 1 / bias_adaptation of them, then
  // an exponential average with that weight: one observation is noisy (the gyro's own white noise
  // over a frame, ~0.016 rad/s per axis for a MEMS gyro at 10 Hz; the visual rotation's error),
  // the bias changes slowly.
  ++bias_observations_;
  const double weight = std::max(params_.bias_adaptation, 1.0 / bias_observations_);
  bias_ += weight * correction;
  bias_ = bias_.cwiseMax(-params_.max_bias).cwiseMin(params_.max_bias);
  return true;
}

void GyroIntegrator::discardBefore(double t)
{
  const double t_imu = t - params_.time_offset;
  while (samples_.size() > 1 && samples_[1].stamp <= t_imu)
    samples_.pop_front();
}

}  // namespace msd_vo
