#ifndef MSD_VO_DATASET_SYNTHETIC_TRAFFIC_H
#define MSD_VO_DATASET_SYNTHETIC_TRAFFIC_H

#include "msd_vo/dataset/synthetic_world.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace msd_vo
{

/**
 * @brief A car of the synthetic traffic: it drives at a constant speed along a route of streets,
 *        on the lane right of their centre line, and is in the world only while it is on its route.
 *
 * Its boxes stay axis-aligned: on each leg of the route it faces along that leg, and at a corner
 * it turns at once (the renderer has no rotated boxes). Its textures move with it.
 */
struct TrafficCar
{
  std::vector<Eigen::Vector2d> route;  ///< centre-line points in driving order, axis-aligned legs, world frame [m]
  double lane_offset = 1.75;           ///< driving line right of the centre line [m]
  double speed = 10.0;                 ///< [m/s], >= 0
  double start = 0.0;                  ///< distance along the route at time 0 [m]; negative: it enters later
  CarShape shape;
};

/// @brief Where a TrafficCar is at one time: the footprint of its body and the way it faces.
struct TrafficCarPlacement
{
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();  ///< footprint corners, world frame [m]
  Eigen::Vector2d hi = Eigen::Vector2d::Zero();
  Eigen::Vector2d forward = Eigen::Vector2d::UnitX();  ///< a world axis, (+-1, 0) or (0, +-1)
};

/// @brief Length of a route [m] (the sum of its legs).
double routeLength(const std::vector<Eigen::Vector2d>& route);

/**
 * @brief Where @p car is at time @p t [s]: its body centred on its driving line, at
 *        start + speed * t along the route.
 * @return nothing before it enters or after it leaves its route (or for a route of under two points)
 */
std::optional<TrafficCarPlacement> placeTrafficCar(const TrafficCar& car, double t);

/**
 * @brief The world at time @p t [s]: @p world with every car of @p traffic that is on its route then.
 * @throws std::invalid_argument when a route has a leg that is not axis-aligned
 */
SyntheticWorld worldWithTraffic(const SyntheticWorld& world, const std::vector<TrafficCar>& traffic, double t);

/// @brief Distance on the ground from @p xy to @p car at time @p t [m]; infinity when the car
///        is not on its route then.
double carClearance(const TrafficCar& car, double t, const Eigen::Vector2d& xy);

/// @brief Distance on the ground from @p xy to the nearest car of @p traffic at time @p t [m];
///        infinity when no car is on its route.
double trafficClearance(const std::vector<TrafficCar>& traffic, double t, const Eigen::Vector2d& xy);

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_SYNTHETIC_TRAFFIC_H
