#include "msd_vo/sim/planned_motion.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace msd_vo
{
namespace
{

constexpr double kPi = 3.14159265358979323846;
constexpr double kStreetExtension = 45.0;  // streets go on past a corner [m] (as the default street)
constexpr double kStreetAhead = 80.0;      // street beyond the end of the drive [m]
constexpr double kStreetBehind = 30.0;     // street behind the start [m]

// The quintic smoothstep and its derivatives in x.
double s5(double x)
{
  return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}
double ds5(double x)
{
  return 30.0 * x * x * (1.0 - x) * (1.0 - x);
}
double dds5(double x)
{
  return 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x);
}

// 5-point Gauss-Legendre on [-1, 1]: exact for polynomials up to degree 9.
constexpr double kNodes[5] = { 0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640, 0.9061798459386640 };
constexpr double kWeights[5] = { 0.5688888888888889, 0.4786286704993665, 0.4786286704993665, 0.2369268850561891,
                                 0.2369268850561891 };

Eigen::Vector2d direction(double heading)
{
  return Eigen::Vector2d(std::cos(heading), std::sin(heading));
}

/// Exact unit vector of quadrant q: keeps the streets exactly axis-aligned.
Eigen::Vector2d quadrantDirection(int q)
{
  static const Eigen::Vector2d directions[4] = { { 1.0, 0.0 }, { 0.0, 1.0 }, { -1.0, 0.0 }, { 0.0, -1.0 } };
  return directions[((q % 4) + 4) % 4];
}

Eigen::Vector2d leftOf(const Eigen::Vector2d& d)
{
  return { -d.y(), d.x() };
}

}  // namespace

void PlannedMotion::Shake::value(double t, double& x, double& dx, double& ddx) const
{
  x = dx = ddx = 0.0;
  for (const Sine& s : part)
  {
    const double angle = s.omega * t + s.phase;
    x += s.amplitude * std::sin(angle);
    dx += s.amplitude * s.omega * std::cos(angle);
    ddx -= s.amplitude * s.omega * s.omega * std::sin(angle);
  }
}

PlannedMotion::PlannedMotion(const PlannedMotionParams& params, double duration, std::uint32_t seed) : params_(params)
{
  const PlannedMotionParams& p = params;
  if (!(p.cruise_speed > 0.0) || !(p.turn_speed >= 0.0) || !(p.turn_duration > 0.0) ||
      !(p.speed_change_duration > 0.0) || !(p.min_straight > 0.0) || !(p.max_straight >= p.min_straight) ||
      !(p.shake_max_hz >= p.shake_min_hz) || !(p.shake_min_hz > 0.0) || !(duration >= 0.0))
    throw std::invalid_argument("planned motion: speeds, durations and frequencies must be positive and ordered");
  SeededRandom random(seed);
  int turn = random.chance(0.5) ? 1 : -1;

  // Phases: straight, slow down, turn, speed up, ... until the duration is covered, then one long
  // straight. Legs (constant heading) collect the points their street must pass.
  std::vector<Eigen::Vector2d> leg_start;  // path position where each leg begins
  std::vector<int> leg_quadrant;
  leg_start.push_back(Eigen::Vector2d::Zero());
  leg_quadrant.push_back(0);
  double t = 0.0;
  double heading = 0.0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  const auto add = [&](double length, double v0, double v1, double turn_angle) {
    Phase phase;
    phase.t0 = t;
    phase.duration = length;
    phase.v0 = v0;
    phase.v1 = v1;
    phase.heading0 = heading;
    phase.turn = turn_angle;
    phase.start = position;
    phases_.push_back(phase);
    position = integrate(phase, t + length);
    t += length;
    heading += turn_angle;
  };
  while (t < duration)
  {
    add(random.uniform(p.min_straight, p.max_straight), p.cruise_speed, p.cruise_speed, 0.0);
    add(p.speed_change_duration, p.cruise_speed, p.turn_speed, 0.0);
    add(p.turn_duration, p.turn_speed, p.turn_speed, turn * 0.5 * kPi);
    leg_quadrant.push_back(leg_quadrant.back() + turn);
    leg_start.push_back(position);
    heading = leg_quadrant.back() * 0.5 * kPi;  // exactly, not the sum of rounded turns
    add(p.speed_change_duration, p.turn_speed, p.cruise_speed, 0.0);
    turn = -turn;  // alternating: a staircase that never crosses itself
  }
  add(1e6, p.cruise_speed, p.cruise_speed, 0.0);  // the end goes on straight

  // Street centre lines: lane_offset left of each leg, from 45 m before the corner with the last
  // leg to 45 m past the corner with the next one.
  const Eigen::Vector2d end = stateAt(duration).T_world_body.translation().head<2>();
  std::vector<Eigen::Vector2d> centre(leg_start.size());
  for (std::size_t k = 0; k < leg_start.size(); ++k)
    centre[k] = leg_start[k] + p.lane_offset * leftOf(quadrantDirection(leg_quadrant[k]));
  Eigen::Vector2d from = centre[0] - kStreetBehind * quadrantDirection(0);
  for (std::size_t k = 0; k < leg_start.size(); ++k)
  {
    const Eigen::Vector2d dir = quadrantDirection(leg_quadrant[k]);
    StreetSegment street;
    street.from = from;
    if (k + 1 < leg_start.size())
    {
      const Eigen::Vector2d corner = centre[k] + (centre[k + 1] - centre[k]).dot(dir) * dir;
      street.to = corner + kStreetExtension * dir;
      from = corner - kStreetExtension * quadrantDirection(leg_quadrant[k + 1]);
    }
    else
    {
      street.to = centre[k] + ((end - centre[k]).dot(dir) + kStreetAhead) * dir;
    }
    const int axis = std::abs(dir.x()) > 0.5 ? 0 : 1;  // exactly axis-aligned
    street.to[1 - axis] = street.from[1 - axis];
    streets_.push_back(street);
  }

  // Shake: three sines per angle; bounce and sway at the step frequency.
  const double degree = kPi / 180.0;
  const double weights[3] = { 0.5, 0.3, 0.2 };
  const auto makeShake = [&](double amplitude, Shake& shake) {
    for (int i = 0; i < 3; ++i)
    {
      shake.part[i].amplitude = weights[i] * amplitude;
      shake.part[i].omega = 2.0 * kPi * random.uniform(p.shake_min_hz, p.shake_max_hz);
      shake.part[i].phase = random.uniform(0.0, 2.0 * kPi);
    }
  };
  makeShake(p.yaw_shake_deg * degree, yaw_);
  makeShake(p.pitch_shake_deg * degree, pitch_);
  makeShake(p.roll_shake_deg * degree, roll_);
  bounce_.part[0] = { p.bounce, 2.0 * kPi * p.step_hz, random.uniform(0.0, 2.0 * kPi) };
  bounce_.part[1] = { 0.3 * p.bounce, 4.0 * kPi * p.step_hz, random.uniform(0.0, 2.0 * kPi) };
  sway_.part[0] = { p.sway, kPi * p.step_hz, random.uniform(0.0, 2.0 * kPi) };
}

double PlannedMotion::peakTurnRate() const
{
  return 1.875 * 0.5 * kPi / params_.turn_duration;
}

std::size_t PlannedMotion::phaseAt(double t) const
{
  const auto after = std::upper_bound(phases_.begin(), phases_.end(), t,
                                      [](double value, const Phase& phase) { return value < phase.t0; });
  return after == phases_.begin() ? 0 : static_cast<std::size_t>(after - phases_.begin()) - 1;
}

Eigen::Vector2d PlannedMotion::integrate(const Phase& phase, double t) const
{
  // The path position: the velocity integrated from the phase start, composite Gauss-Legendre with
  // 8 panels per second (errors far below a micrometre).
  const double length = t - phase.t0;
  const int panels = std::max(1, static_cast<int>(std::ceil(std::abs(length) * 8.0)));
  const double h = length / panels;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int k = 0; k < panels; ++k)
  {
    const double mid = phase.t0 + (k + 0.5) * h;
    for (int n = 0; n < 5; ++n)
    {
      const double tau = mid + 0.5 * h * kNodes[n];
      const double x = std::clamp((tau - phase.t0) / phase.duration, 0.0, 1.0);
      const double v = phase.v0 + (phase.v1 - phase.v0) * s5(x);
      sum += kWeights[n] * v * direction(phase.heading0 + phase.turn * s5(x));
    }
  }
  return phase.start + 0.5 * h * sum;
}

void PlannedMotion::pathAt(double t, double& v, double& dv, double& heading, double& dheading, double& ddheading,
                           Eigen::Vector2d& position) const
{
  const Phase& phase = phases_[phaseAt(t)];
  const double x = std::clamp((t - phase.t0) / phase.duration, 0.0, 1.0);
  const double inside = (t >= phase.t0 && t <= phase.t0 + phase.duration) ? 1.0 : 0.0;
  v = phase.v0 + (phase.v1 - phase.v0) * s5(x);
  dv = inside * (phase.v1 - phase.v0) * ds5(x) / phase.duration;
  heading = phase.heading0 + phase.turn * s5(x);
  dheading = inside * phase.turn * ds5(x) / phase.duration;
  ddheading = inside * phase.turn * dds5(x) / (phase.duration * phase.duration);
  position = integrate(phase, t);
}

MotionState PlannedMotion::stateAt(double t) const
{
  double v, dv, psi, dpsi, ddpsi;
  Eigen::Vector2d path;
  pathAt(t, v, dv, psi, dpsi, ddpsi, path);
  double yaw, dyaw, ddyaw, pitch, dpitch, ddpitch, roll, droll, ddroll, up, dup, ddup, side, dside, ddside;
  yaw_.value(t, yaw, dyaw, ddyaw);
  pitch_.value(t, pitch, dpitch, ddpitch);
  roll_.value(t, roll, droll, ddroll);
  bounce_.value(t, up, dup, ddup);
  sway_.value(t, side, dside, ddside);

  MotionState state;
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(psi + yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
  state.T_world_body.linear() = rz * ry * rx;
  // Body rates of R = Rz(a) Ry(b) Rx(c): Rx^T Ry^T (0, 0, a') + Rx^T (0, b', 0) + (c', 0, 0).
  state.angular_velocity = rx.transpose() * ry.transpose() * Eigen::Vector3d(0.0, 0.0, dpsi + dyaw) +
                           rx.transpose() * Eigen::Vector3d(0.0, dpitch, 0.0) + Eigen::Vector3d(droll, 0.0, 0.0);

  const Eigen::Vector2d d = direction(psi);
  const Eigen::Vector2d n = leftOf(d);
  const Eigen::Vector2d xy = path + side * n;
  state.T_world_body.translation() = Eigen::Vector3d(xy.x(), xy.y(), params_.camera_height + up);
  const Eigen::Vector2d vel = v * d + dside * n - side * dpsi * d;
  const Eigen::Vector2d acc = dv * d + v * dpsi * n + ddside * n - 2.0 * dside * dpsi * d -
                              side * (ddpsi * d + dpsi * dpsi * n);
  state.velocity = Eigen::Vector3d(vel.x(), vel.y(), dup);
  state.acceleration = Eigen::Vector3d(acc.x(), acc.y(), ddup);
  return state;
}

}  // namespace msd_vo
