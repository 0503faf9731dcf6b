#ifndef MSD_VO_SIM_PLANNED_MOTION_H
#define MSD_VO_SIM_PLANNED_MOTION_H

#include "msd_vo/dataset/synthetic_motion.h"
#include "msd_vo/dataset/synthetic_world.h"

#include <cstdint>
#include <vector>

namespace msd_vo
{

/**
 * @brief The shape of a planned drive or walk through the staircase of streets: straights at a
 *        cruise speed, 90 deg turns (alternating left and right) at a turn speed, optional hand
 *        shake. Everything is an analytic function of time (the heading and speed changes follow
 *        the quintic smoothstep 10x^3 - 15x^4 + 6x^5, so yaw rate and acceleration are continuous).
 */
struct PlannedMotionParams
{
  double cruise_speed = 6.0;            ///< speed on the straights [m/s], > 0
  double turn_speed = 0.8;              ///< speed through a turn [m/s], >= 0
  double turn_duration = 1.0;           ///< time of a 90 deg heading change [s]; peak yaw rate 1.875 * 90 deg / turn_duration
  double speed_change_duration = 2.0;   ///< time from cruise to turn speed and back [s], > 0
  double min_straight = 3.0;            ///< shortest time at cruise speed between two turns [s], > 0
  double max_straight = 6.0;            ///< longest [s], >= min_straight
  double camera_height = 1.65;          ///< left camera above the road [m]
  double lane_offset = 1.75;            ///< path right of the street centre line [m]
  // Hand shake: each angle a sum of three sines (relative amplitudes 0.5, 0.3, 0.2, frequencies
  // uniform in [shake_min_hz, shake_max_hz], random phases), so it never exceeds its amplitude.
  double yaw_shake_deg = 0.0;           ///< [deg]
  double pitch_shake_deg = 0.0;         ///< [deg]
  double roll_shake_deg = 0.0;          ///< [deg]
  double shake_min_hz = 0.8;            ///< [Hz]
  double shake_max_hz = 3.0;            ///< [Hz]
  double step_hz = 1.9;                 ///< step frequency of a walker [Hz]
  double bounce = 0.0;                  ///< vertical motion at the step frequency (and 0.3 of it at twice that) [m]
  double sway = 0.0;                    ///< sideways motion at half the step frequency [m]
};

/**
 * @brief A planned motion (PlannedMotionParams) long enough for @p duration seconds, with the
 *        street centre lines that fit it.
 */
class PlannedMotion : public SyntheticMotion
{
public:
  /**
   * @param duration the motion covers [0, duration] (and a little more) [s]
   * @param seed straight lengths, the first turn's direction and the shake
   */
  PlannedMotion(const PlannedMotionParams& params, double duration, std::uint32_t seed);

  MotionState stateAt(double t) const override;

  /// @brief Street centre lines along the path (axis-aligned), for SyntheticWorld::makeTown.
  const std::vector<StreetSegment>& streets() const
  {
    return streets_;
  }

  /// @brief Largest yaw rate of the plan (turns only, without the shake) [rad/s].
  double peakTurnRate() const;

private:
  struct Phase
  {
    double t0 = 0.0;       // start [s]
    double duration = 0.0;
    double v0 = 0.0;       // speed at the start and at the end [m/s]
    double v1 = 0.0;
    double heading0 = 0.0; // [rad]
    double turn = 0.0;     // heading change over the phase [rad]
    Eigen::Vector2d start = Eigen::Vector2d::Zero();  // path position at t0
  };
  struct Sine
  {
    double amplitude = 0.0, omega = 0.0, phase = 0.0;
  };
  struct Shake
  {
    Sine part[3];
    void value(double t, double& x, double& dx, double& ddx) const;
  };

  /// Speed, heading and their derivatives on the path at @p t, and the path position.
  void pathAt(double t, double& v, double& dv, double& heading, double& dheading, double& ddheading,
              Eigen::Vector2d& position) const;
  std::size_t phaseAt(double t) const;
  Eigen::Vector2d integrate(const Phase& phase, double t) const;

  PlannedMotionParams params_;
  std::vector<Phase> phases_;
  std::vector<StreetSegment> streets_;
  Shake yaw_, pitch_, roll_, bounce_, sway_;
};

}  // namespace msd_vo

#endif  // MSD_VO_SIM_PLANNED_MOTION_H
