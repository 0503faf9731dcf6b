#include "msd_vo/sim/traffic.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{
namespace
{

/// Where two consecutive perpendicular streets' centre lines cross.
Eigen::Vector2d cornerOf(const StreetSegment& in, const StreetSegment& out)
{
  const bool in_along_x = in.from.y() == in.to.y();
  return in_along_x ? Eigen::Vector2d(out.from.x(), in.from.y()) : Eigen::Vector2d(in.from.x(), out.from.y());
}

/// Distance along @p route to its point nearest @p xy [m].
double distanceAlong(const std::vector<Eigen::Vector2d>& route, const Eigen::Vector2d& xy)
{
  double best = 0.0;
  double best_gap = std::numeric_limits<double>::infinity();
  double walked = 0.0;
  for (std::size_t i = 1; i < route.size(); ++i)
  {
    const Eigen::Vector2d leg = route[i] - route[i - 1];
    const double length = leg.norm();
    const double along = std::clamp((xy - route[i - 1]).dot(leg) / length, 0.0, length);
    const double gap = (route[i - 1] + along * leg / length - xy).norm();
    if (gap < best_gap)
    {
      best_gap = gap;
      best = walked + along;
    }
    walked += length;
  }
  return best;
}

/// The cameras' ground positions at time t, between the frames (linear: the check's step is a
/// tenth of a frame, far below a car's size).
struct CameraTrack
{
  const SyntheticTrajectory& trajectory;
  double baseline;

  std::size_t steps() const
  {
    return trajectory.times.empty() ? 0 : 10 * (trajectory.times.size() - 1) + 1;
  }

  void at(std::size_t step, double& t, Eigen::Vector2d& left, Eigen::Vector2d& right) const
  {
    const std::size_t frame = std::min(step / 10, trajectory.times.size() - 1);
    const std::size_t next = std::min(frame + 1, trajectory.times.size() - 1);
    const double w = static_cast<double>(step % 10) / 10.0;
    const Eigen::Isometry3d& a = trajectory.T_world_left[frame];
    const Eigen::Isometry3d& b = trajectory.T_world_left[next];
    const Eigen::Vector3d offset(baseline, 0.0, 0.0);
    t = (1.0 - w) * trajectory.times[frame] + w * trajectory.times[next];
    left = ((1.0 - w) * a.translation() + w * b.translation()).head<2>();
    right = ((1.0 - w) * (a * offset) + w * (b * offset)).head<2>();
  }
};

bool keepsClear(const TrafficCar& car, const CameraTrack& track, double min_clearance)
{
  for (std::size_t step = 0; step < track.steps(); ++step)
  {
    double t = 0.0;
    Eigen::Vector2d left;
    Eigen::Vector2d right;
    track.at(step, t, left, right);
    if (std::min(carClearance(car, t, left), carClearance(car, t, right)) < min_clearance)
      return false;
  }
  return true;
}

/// When the drive passes nearest @p corner [s]; nothing when it ends more than 15 m before it.
std::optional<double> arrivalAt(const SyntheticTrajectory& trajectory, const Eigen::Vector2d& corner)
{
  std::size_t nearest = 0;
  for (std::size_t i = 1; i < trajectory.T_world_left.size(); ++i)
  {
    if ((trajectory.T_world_left[i].translation().head<2>() - corner).norm() <
        (trajectory.T_world_left[nearest].translation().head<2>() - corner).norm())
      nearest = i;
  }
  if ((trajectory.T_world_left[nearest].translation().head<2>() - corner).norm() > 15.0)
    return std::nullopt;
  return trajectory.times[nearest];
}

/// The route through @p trajectory's streets: the first street's start, each corner, the last street's end.
std::vector<Eigen::Vector2d> routeOf(const SyntheticTrajectory& trajectory)
{
  const std::vector<StreetSegment>& streets = trajectory.streets;
  std::vector<Eigen::Vector2d> route = { streets.front().from };
  for (std::size_t k = 0; k + 1 < streets.size(); ++k)
    route.push_back(cornerOf(streets[k], streets[k + 1]));
  route.push_back(streets.back().to);
  return route;
}

void checkTrajectory(const SyntheticTrajectory& trajectory, const char* who)
{
  if (trajectory.streets.empty() || trajectory.T_world_left.size() != trajectory.times.size() ||
      trajectory.times.empty())
    throw std::invalid_argument(std::string(who) + ": the trajectory has no streets or no frames");
}

}  // namespace

std::vector<TrafficCar> makeTraffic(const SyntheticTrajectory& trajectory, const SyntheticSequenceOptions& options,
                                    const TrafficParams& params)
{
  checkTrajectory(trajectory, "makeTraffic");
  const std::vector<StreetSegment>& streets = trajectory.streets;
  const std::vector<Eigen::Vector2d> route = routeOf(trajectory);
  const double length = routeLength(route);
  const double duration = trajectory.times.back() - trajectory.times.front();
  const double lane = options.trajectory.lane_offset;

  SeededRandom random(options.seed ^ 0x3c6ef372U);
  std::vector<TrafficCar> candidates;
  const auto addCar = [&](const std::vector<Eigen::Vector2d>& path, double speed, double start) {
    TrafficCar car;
    car.route = path;
    car.lane_offset = lane;
    car.speed = speed;
    car.start = start;
    car.shape = CarShape::draw(random);
    candidates.push_back(car);
  };

  // The oncoming stream: the route driven backwards, filling it at time 0 and entering after.
  const std::vector<Eigen::Vector2d> backwards(route.rbegin(), route.rend());
  for (double start = -params.oncoming_speed * duration; start < length;
       start += random.uniform(params.oncoming_min_gap, params.oncoming_max_gap))
    addCar(backwards, params.oncoming_speed, start);

  // Cars ahead in the drive's lane, pulling away.
  const double drive_start = distanceAlong(route, trajectory.T_world_left.front().translation().head<2>());
  double ahead = drive_start;
  for (int i = 0; i < params.leading_cars; ++i)
  {
    ahead += random.uniform(20.0, 35.0);
    addCar(route, params.leading_speed, ahead);
  }

  // At each corner the drive reaches: one car from each side of the street it turns into,
  // straight across the junction 1.5-3 s before the drive gets there.
  for (std::size_t k = 1; k < streets.size(); ++k)
  {
    const Eigen::Vector2d corner = route[k];
    const std::optional<double> reached = arrivalAt(trajectory, corner);
    if (!reached)
      continue;  // the drive ends before this corner
    const double arrival = *reached;
    for (const bool with_the_drive : { true, false })
    {
      std::vector<Eigen::Vector2d> path = { streets[k].from, streets[k].to };
      if (!with_the_drive)
        std::reverse(path.begin(), path.end());
      const double at_corner = distanceAlong(path, corner);
      const double crossing = arrival - random.uniform(1.5, 3.0);
      addCar(path, params.crossing_speed, at_corner - params.crossing_speed * crossing);
    }
  }

  const CameraTrack track{ trajectory, options.camera.baseline };
  std::vector<TrafficCar> traffic;
  for (const TrafficCar& car : candidates)
  {
    if (keepsClear(car, track, params.min_clearance))
      traffic.push_back(car);
  }
  return traffic;
}

std::vector<TrafficCar> makeCrossingTruck(const SyntheticTrajectory& trajectory,
                                          const SyntheticSequenceOptions& options, const CrossingTruckParams& params)
{
  checkTrajectory(trajectory, "makeCrossingTruck");
  const std::vector<StreetSegment>& streets = trajectory.streets;
  const std::vector<Eigen::Vector2d> route = routeOf(trajectory);
  SeededRandom random(options.seed ^ 0x510e527fU);
  const CameraTrack track{ trajectory, options.camera.baseline };
  for (std::size_t k = 1; k < streets.size(); ++k)
  {
    const std::optional<double> arrival = arrivalAt(trajectory, route[k]);
    if (!arrival)
      break;
    // Along the street the drive turns into, first against the drive's direction, then with it,
    // its middle across the drive's lane params.lead_time before the drive gets there.
    for (const bool with_the_drive : { false, true })
    {
      TrafficCar truck;
      truck.route = { streets[k].from, streets[k].to };
      if (!with_the_drive)
        std::reverse(truck.route.begin(), truck.route.end());
      truck.lane_offset = options.trajectory.lane_offset;
      truck.speed = params.speed;
      truck.start = distanceAlong(truck.route, route[k]) - params.speed * (*arrival - params.lead_time);
      truck.shape = CarShape::drawTruck(random);
      if (keepsClear(truck, track, params.min_clearance))
        return { truck };
    }
  }
  std::ostringstream why;
  why << "makeCrossingTruck: no corner of the drive where the truck keeps " << params.min_clearance
      << " m from the cameras (a drive of " << trajectory.times.size() << " frames)";
  throw std::runtime_error(why.str());
}

}  // namespace msd_vo
