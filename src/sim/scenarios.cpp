#include "msd_vo/sim/scenarios.h"

#include "msd_vo/sim/planned_motion.h"
#include "msd_vo/sim/traffic.h"

#include <memory>
#include <stdexcept>

namespace msd_vo
{
namespace
{

/// Frames of a PlannedMotion: the left camera at each frame time, the streets along it.
SyntheticTrajectory plannedTrajectory(const SyntheticSequenceOptions& options, PlannedMotionParams params)
{
  const std::string why = options.validate();
  if (!why.empty())
    throw std::invalid_argument("synthetic sequence options: " + why);
  params.camera_height = options.trajectory.camera_height;
  params.lane_offset = options.trajectory.lane_offset;
  const double duration = (options.frames - 1) / options.rate;
  // Its own seed: the drive differs from the default street's, the town follows the streets.
  auto motion = std::make_shared<PlannedMotion>(params, duration, options.seed ^ 0xbb67ae85U);
  SyntheticTrajectory trajectory;
  trajectory.streets = motion->streets();
  Eigen::Isometry3d body_to_camera = Eigen::Isometry3d::Identity();
  body_to_camera.linear() = bodyFromCamera();
  for (int frame = 0; frame < options.frames; ++frame)
  {
    const double t = frame / options.rate;
    Eigen::Isometry3d pose = motion->stateAt(t).T_world_body * body_to_camera;
    trajectory.T_world_left.push_back(pose);
    trajectory.times.push_back(t);
    if (frame > 0)
      trajectory.path_length +=
          (trajectory.T_world_left[frame].translation() - trajectory.T_world_left[frame - 1].translation()).norm();
  }
  trajectory.motion = motion;
  return trajectory;
}

SyntheticTrajectory makeStreet(const SyntheticSequenceOptions& options)
{
  return makeSyntheticTrajectory(options);
}

SyntheticTrajectory makeFastTurns(const SyntheticSequenceOptions& options)
{
  // A small vehicle (a delivery robot, a go-kart) that brakes into each corner and swings round:
  // 90 deg in 1 s, a peak yaw rate of 169 deg/s, between straights at 6 m/s.
  PlannedMotionParams p;
  p.cruise_speed = 6.0;
  p.turn_speed = 0.8;
  p.turn_duration = 1.0;
  p.speed_change_duration = 2.0;
  p.min_straight = 2.0;
  p.max_straight = 4.0;
  return plannedTrajectory(options, p);
}

SyntheticTrajectory makeHandheld(const SyntheticSequenceOptions& options)
{
  // A walker holding the stereo rig in front of them: 1.4 m/s, steps at 1.9 Hz, the hands shaking
  // by a few degrees at 0.8-3 Hz; slow turns at the corners.
  PlannedMotionParams p;
  p.cruise_speed = 1.4;
  p.turn_speed = 1.0;
  p.turn_duration = 3.0;
  p.speed_change_duration = 1.0;
  p.min_straight = 12.0;
  p.max_straight = 20.0;
  p.yaw_shake_deg = 3.0;
  p.pitch_shake_deg = 3.0;
  p.roll_shake_deg = 2.0;
  p.shake_min_hz = 0.8;
  p.shake_max_hz = 3.0;
  p.step_hz = 1.9;
  p.bounce = 0.03;
  p.sway = 0.03;
  return plannedTrajectory(options, p);
}

SyntheticTrajectory makeTurns(const SyntheticSequenceOptions& options)
{
  // A car in a grid of streets: straights at 10 m/s, slowing to 4 m/s for each 90 deg turn at an
  // intersection, taken in 2.8 s (peak yaw rate 1.875 * 90 / 2.8 = 60 deg/s).
  PlannedMotionParams p;
  p.cruise_speed = 10.0;
  p.turn_speed = 4.0;
  p.turn_duration = 2.8;
  p.speed_change_duration = 2.5;
  p.min_straight = 2.0;
  p.max_straight = 5.0;
  return plannedTrajectory(options, p);
}

SyntheticTrajectory makeHighway(const SyntheticSequenceOptions& options)
{
  // 27 m/s (97 km/h) on straights of 25-40 s (0.7-1.1 km), slowing to 12 m/s for a 90 deg turn
  // onto the next road in 4 s (an exit; peak yaw rate 42 deg/s). A wider curve would leave the
  // town's street grid.
  PlannedMotionParams p;
  p.cruise_speed = 27.0;
  p.turn_speed = 12.0;
  p.turn_duration = 4.0;
  p.speed_change_duration = 5.0;
  p.min_straight = 25.0;
  p.max_straight = 40.0;
  return plannedTrajectory(options, p);
}

SyntheticTrajectory makeStreetWithTraffic(const SyntheticSequenceOptions& options)
{
  SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  trajectory.traffic = makeTraffic(trajectory, options);
  return trajectory;
}

SyntheticTrajectory makeStreetWithCrossingTruck(const SyntheticSequenceOptions& options)
{
  SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  trajectory.traffic = makeCrossingTruck(trajectory, options);
  return trajectory;
}

void openRoadside(SyntheticSequenceOptions& options)
{
  // A highway's roadside: a wide road, no parked cars, buildings far back (sparse near structure,
  // most of the view is the far field).
  options.town.road_half_width = 11.0;
  options.town.parked_car_probability = 0.0;
  options.town.sidewalk_width = 8.0;
  options.town.max_setback = 25.0;
}

void exposureSteps(SyntheticSequenceOptions& options)
{
  // The default street seen by a camera whose auto-exposure jumps: each frame 0.7, 1 or 1.3 times
  // the nominal exposure.
  options.photometric.exposure_step = 0.3;
}

}  // namespace

const std::vector<SyntheticScenario>& syntheticScenarios()
{
  static const std::vector<SyntheticScenario> table = {
    { "street", "the default: a car drive through the town, 8-12 m/s, smooth 90 deg turns at 5 m/s, one stop",
      &makeStreet },
    { "fast_turns", "a small vehicle braking into each corner and turning 90 deg in 1 s (peak yaw rate 169 deg/s)",
      &makeFastTurns },
    { "handheld", "a walker at 1.4 m/s with a hand-held rig: shake of 2-3 deg at 0.8-3 Hz, bounce and sway",
      &makeHandheld },
    { "turns", "a car in a street grid: 10 m/s, 90 deg turns at intersections at 4 m/s (peak yaw rate 60 deg/s)",
      &makeTurns },
    { "highway", "27 m/s on a wide road with an open roadside (no parked cars, buildings 8-33 m back), 0.7-1.1 km straights",
      &makeHighway, &openRoadside },
    { "exposure", "the default street with exposure steps: each frame 0.7, 1 or 1.3 times the nominal brightness",
      &makeStreet, &exposureSteps },
    { "traffic", "the default street with traffic: an oncoming stream, cars ahead, cars crossing each corner",
      &makeStreetWithTraffic },
    { "truck", "the default street; at its first corner a box truck crosses just in front, filling most of the view",
      &makeStreetWithCrossingTruck },
  };
  return table;
}

const SyntheticScenario* findSyntheticScenario(const std::string& name)
{
  for (const SyntheticScenario& scenario : syntheticScenarios())
  {
    if (scenario.name == name)
      return &scenario;
  }
  return nullptr;
}

namespace
{

const SyntheticScenario& scenarioNamed(const std::string& name)
{
  const SyntheticScenario* scenario = findSyntheticScenario(name);
  if (!scenario)
  {
    std::string known;
    for (const SyntheticScenario& s : syntheticScenarios())
      known += (known.empty() ? "" : ", ") + s.name;
    throw std::invalid_argument("unknown scenario '" + name + "' (known: " + known + ")");
  }
  return *scenario;
}

}  // namespace

SyntheticSequenceOptions applyScenario(const std::string& name, SyntheticSequenceOptions options)
{
  const SyntheticScenario& scenario = scenarioNamed(name);
  if (scenario.adjust)
    scenario.adjust(options);
  return options;
}

SyntheticTrajectory makeScenarioTrajectory(const std::string& name, const SyntheticSequenceOptions& options)
{
  return scenarioNamed(name).make(options);
}

}  // namespace msd_vo
