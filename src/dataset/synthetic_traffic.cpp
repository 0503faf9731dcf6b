#include "msd_vo/dataset/synthetic_traffic.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace msd_vo
{
namespace
{

/// The unit direction of an axis-aligned leg (exact: +-1 and 0), or zero for a leg that is not.
Eigen::Vector2d legDirection(const Eigen::Vector2d& from, const Eigen::Vector2d& to)
{
  const Eigen::Vector2d delta = to - from;
  if (delta.y() == 0.0 && delta.x() != 0.0)
    return Eigen::Vector2d(delta.x() > 0.0 ? 1.0 : -1.0, 0.0);
  if (delta.x() == 0.0 && delta.y() != 0.0)
    return Eigen::Vector2d(0.0, delta.y() > 0.0 ? 1.0 : -1.0);
  return Eigen::Vector2d::Zero();
}

}  // namespace

double routeLength(const std::vector<Eigen::Vector2d>& route)
{
  double length = 0.0;
  for (std::size_t i = 1; i < route.size(); ++i)
    length += (route[i] - route[i - 1]).norm();
  return length;
}

std::optional<TrafficCarPlacement> placeTrafficCar(const TrafficCar& car, double t)
{
  double along = car.start + car.speed * t;
  if (car.route.size() < 2 || along < 0.0)
    return std::nullopt;
  for (std::size_t i = 1; i < car.route.size(); ++i)
  {
    const double leg = (car.route[i] - car.route[i - 1]).norm();
    if (along > leg)
    {
      along -= leg;
      continue;
    }
    const Eigen::Vector2d forward = legDirection(car.route[i - 1], car.route[i]);
    if (forward.isZero())
      throw std::invalid_argument("traffic: a leg of a car's route is not axis-aligned");
    const Eigen::Vector2d right(forward.y(), -forward.x());
    const Eigen::Vector2d centre = car.route[i - 1] + along * forward + car.lane_offset * right;
    const Eigen::Vector2d half =
        0.5 * (car.shape.length * forward.cwiseAbs() + car.shape.width * right.cwiseAbs());
    TrafficCarPlacement placement;
    placement.lo = centre - half;
    placement.hi = centre + half;
    placement.forward = forward;
    return placement;
  }
  return std::nullopt;
}

SyntheticWorld worldWithTraffic(const SyntheticWorld& world, const std::vector<TrafficCar>& traffic, double t)
{
  SyntheticWorld moment = world;
  for (const TrafficCar& car : traffic)
  {
    if (const std::optional<TrafficCarPlacement> placement = placeTrafficCar(car, t))
      moment.addCar(car.shape, placement->lo, placement->hi, placement->forward, true);
  }
  return moment;
}

double carClearance(const TrafficCar& car, double t, const Eigen::Vector2d& xy)
{
  const std::optional<TrafficCarPlacement> placement = placeTrafficCar(car, t);
  if (!placement)
    return std::numeric_limits<double>::infinity();
  return (placement->lo - xy).cwiseMax(xy - placement->hi).cwiseMax(Eigen::Vector2d::Zero()).norm();
}

double trafficClearance(const std::vector<TrafficCar>& traffic, double t, const Eigen::Vector2d& xy)
{
  double nearest = std::numeric_limits<double>::infinity();
  for (const TrafficCar& car : traffic)
    nearest = std::min(nearest, carClearance(car, t, xy));
  return nearest;
}

}  // namespace msd_vo
