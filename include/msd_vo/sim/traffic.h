#ifndef MSD_VO_SIM_TRAFFIC_H
#define MSD_VO_SIM_TRAFFIC_H

#include "msd_vo/dataset/synthetic_sequence.h"

#include <vector>

namespace msd_vo
{

/// @brief How much traffic makeTraffic puts on the drive's streets.
struct TrafficParams
{
  double oncoming_speed = 11.0;     ///< the stream in the other lane of the drive's streets [m/s]
  double oncoming_min_gap = 25.0;   ///< shortest distance between two oncoming cars [m]
  double oncoming_max_gap = 70.0;   ///< longest [m]
  int leading_cars = 2;             ///< cars ahead in the drive's own lane, driving away [count]
  double leading_speed = 14.0;      ///< [m/s], faster than the drive, so they never come closer
  double crossing_speed = 9.0;      ///< cars crossing each corner the drive turns at, just before it [m/s]
  double min_clearance = 1.5;       ///< a car that comes closer to a camera than this is left out [m]
};

/**
 * @brief Traffic for a drive through the synthetic town: an oncoming stream along the whole route
 *        (it turns at the corners, so it crosses the view there), cars driving ahead in the drive's
 *        lane, and at each corner a car on each side crossing the junction shortly before the
 *        drive reaches it.
 *
 * The route is the streets' centre lines from the first street's start through each corner to
 * the last street's end. Every car keeps at least params.min_clearance from both cameras at
 * every moment (checked at ten times the frame rate): one that would not is left out, so the
 * traffic never hits the drive. Deterministic for a given trajectory and options.
 * @param trajectory the drive (its streets, frame poses and times)
 * @param options the sequence: its seed (the cars' places and paint), the baseline (the right
 *        camera keeps clear too) and the lane offset (the cars' driving line, as the drive's)
 * @throws std::invalid_argument when the trajectory has no streets or no frames
 */
std::vector<TrafficCar> makeTraffic(const SyntheticTrajectory& trajectory, const SyntheticSequenceOptions& options,
                                    const TrafficParams& params = TrafficParams());

/// @brief The truck of makeCrossingTruck.
struct CrossingTruckParams
{
  double speed = 10.0;         ///< [m/s]
  double lead_time = 1.4;      ///< its middle crosses the drive's lane this long before the drive gets there [s]
  double min_clearance = 1.5;  ///< it must keep this far from both cameras at every moment [m]
};

/**
 * @brief One box truck (CarShape::drawTruck) crossing the first corner the drive turns at, just
 *        in front of it, so that for about a second it fills most of the view: the case of a
 *        moving object that outnumbers the static scene's features.
 *
 * It drives along the street the drive turns into, against the drive's direction if it keeps
 * params.min_clearance from both cameras so (checked at ten times the frame rate), else with it,
 * else at the next corner. Deterministic for a given trajectory and options.
 * @throws std::invalid_argument when the trajectory has no streets or no frames
 * @throws std::runtime_error when no corner of the drive leaves the truck enough clearance
 */
std::vector<TrafficCar> makeCrossingTruck(const SyntheticTrajectory& trajectory,
                                          const SyntheticSequenceOptions& options,
                                          const CrossingTruckParams& params = CrossingTruckParams());

}  // namespace msd_vo

#endif  // MSD_VO_SIM_TRAFFIC_H
