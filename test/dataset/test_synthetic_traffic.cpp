// The traffic of the synthetic town (issue 12, scenario "traffic"): cars on their routes, their
// textures moving with them, the traffic keeping clear of the drive, the scenario's frames.

#include "msd_vo/dataset/synthetic_sequence.h"
#include "msd_vo/dataset/synthetic_traffic.h"
#include "msd_vo/sim/scenarios.h"
#include "msd_vo/sim/traffic.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

namespace msd_vo
{
namespace
{

/// A car on an L-shaped route: 20 m east from the origin, then 30 m north.
TrafficCar lCar(double start, double speed)
{
  TrafficCar car;
  car.route = { { 0.0, 0.0 }, { 20.0, 0.0 }, { 20.0, 30.0 } };
  car.lane_offset = 1.75;
  car.speed = speed;
  car.start = start;
  car.shape.length = 4.0;
  car.shape.width = 2.0;
  return car;
}

TEST(SyntheticTraffic, CarsDriveTheirRouteOnTheRightLane)
{
  const TrafficCar car = lCar(-10.0, 5.0);
  EXPECT_DOUBLE_EQ(routeLength(car.route), 50.0);
  EXPECT_FALSE(placeTrafficCar(car, 1.9)) << "not on its route before it enters";

  // t = 4 s: 10 m along the first leg, facing east, 1.75 m right (south) of the centre line.
  const auto east = placeTrafficCar(car, 4.0);
  ASSERT_TRUE(east);
  EXPECT_EQ(east->forward, Eigen::Vector2d(1.0, 0.0));
  EXPECT_NEAR(0.5 * (east->lo.x() + east->hi.x()), 10.0, 1e-12);
  EXPECT_NEAR(0.5 * (east->lo.y() + east->hi.y()), -1.75, 1e-12);
  EXPECT_NEAR(east->hi.x() - east->lo.x(), 4.0, 1e-12) << "its length along the way it faces";
  EXPECT_NEAR(east->hi.y() - east->lo.y(), 2.0, 1e-12);

  // t = 8 s: 10 m up the second leg, facing north, right of it is east.
  const auto north = placeTrafficCar(car, 8.0);
  ASSERT_TRUE(north);
  EXPECT_EQ(north->forward, Eigen::Vector2d(0.0, 1.0));
  EXPECT_NEAR(0.5 * (north->lo.x() + north->hi.x()), 21.75, 1e-12);
  EXPECT_NEAR(0.5 * (north->lo.y() + north->hi.y()), 10.0, 1e-12);
  EXPECT_NEAR(north->hi.y() - north->lo.y(), 4.0, 1e-12);

  EXPECT_TRUE(placeTrafficCar(car, 12.0)) << "at the end of its route";
  EXPECT_FALSE(placeTrafficCar(car, 12.1)) << "gone after it";

  TrafficCar diagonal = lCar(0.0, 1.0);
  diagonal.route = { { 0.0, 0.0 }, { 5.0, 5.0 } };
  EXPECT_THROW(placeTrafficCar(diagonal, 1.0), std::invalid_argument);
}

TEST(SyntheticTraffic, ClearanceIsTheDistanceToTheNearestCarOnItsRoute)
{
  const std::vector<TrafficCar> traffic = { lCar(0.0, 5.0) };
  // t = 2 s: the body spans x 8..12, y -2.75..-0.75.
  EXPECT_NEAR(trafficClearance(traffic, 2.0, Eigen::Vector2d(10.0, 1.25)), 2.0, 1e-12);
  EXPECT_NEAR(trafficClearance(traffic, 2.0, Eigen::Vector2d(15.0, -1.75)), 3.0, 1e-12);
  EXPECT_EQ(trafficClearance(traffic, 2.0, Eigen::Vector2d(10.0, -1.0)), 0.0) << "inside it";
  EXPECT_TRUE(std::isinf(trafficClearance(traffic, 20.0, Eigen::Vector2d(10.0, 1.25)))) << "no car on its route";
}

// A moving car's paint moves with it: the car moved by d and the camera moved by d give the same
// image; glued to the world (moving = false) its texture would slide over it and the images differ.
TEST(SyntheticTraffic, AMovingCarCarriesItsTexture)
{
  SeededRandom random(7);
  const CarShape shape = CarShape::draw(random);
  StereoCamera camera = SyntheticSequenceOptions::kittiCamera();
  camera.cx = 160.0;
  camera.cy = 60.0;
  const cv::Size size(320, 120);
  Eigen::Isometry3d camera_pose = Eigen::Isometry3d::Identity();
  camera_pose.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // optical z along world x, y down
  camera_pose.translation() = Eigen::Vector3d(-8.0, 0.3, 1.2);
  const Eigen::Vector2d lo(0.0, -1.0);
  const Eigen::Vector2d hi(lo + Eigen::Vector2d(shape.length, shape.width));
  const Eigen::Vector2d move(3.37, 1.91);
  for (const bool moving : { true, false })
  {
    SyntheticWorld here;
    here.addCar(shape, lo, hi, Eigen::Vector2d(1.0, 0.0), moving);
    SyntheticWorld there;
    there.addCar(shape, lo + move, hi + move, Eigen::Vector2d(1.0, 0.0), moving);
    Eigen::Isometry3d moved_pose = camera_pose;
    moved_pose.translation().head<2>() += move;
    const cv::Mat a = here.renderView(camera, camera_pose, size);
    const cv::Mat b = there.renderView(camera, moved_pose, size);
    const double difference = cv::norm(a, b, cv::NORM_L1) / (size.area());

    if (moving)
      EXPECT_LT(difference, 0.05) << "grey levels per pixel";
    else
      EXPECT_GT(difference, 1.0) << "grey levels per pixel";
  }
  SyntheticWorld world;
  EXPECT_THROW(world.addCar(shape, lo, hi, Eigen::Vector2d(0.6, 0.8), true), std::invalid_argument);
}

SyntheticSequenceOptions smallOptions(int frames)
{
  SyntheticSequenceOptions options;
  options.frames = frames;
  options.cropImages(320, 120);
  return options;
}

TEST(SyntheticTraffic, TheScenarioKeepsItsCarsClearOfTheDrive)
{
  const SyntheticSequenceOptions options = smallOptions(300);
  const SyntheticTrajectory street = makeScenarioTrajectory("street", options);
  const SyntheticTrajectory traffic = makeScenarioTrajectory("traffic", options);
  EXPECT_TRUE(street.traffic.empty());
  ASSERT_EQ(traffic.T_world_left.size(), street.T_world_left.size());
  for (std::size_t i = 0; i < street.T_world_left.size(); ++i)
    EXPECT_TRUE(traffic.T_world_left[i].matrix() == street.T_world_left[i].matrix())
        << "the drive of the street, frame " << i;
  ASSERT_GE(traffic.traffic.size(), 10u);

  // Every car keeps 1.5 m from both cameras, checked at 100 Hz; and the traffic passes by: at
  // some moment a car is within 5 m, and cars are in view at most frames.
  const TrafficParams params;
  double nearest = std::numeric_limits<double>::infinity();
  std::size_t frames_with_a_car_ahead = 0;
  for (std::size_t i = 0; i + 1 < traffic.T_world_left.size(); ++i)
  {
    bool car_ahead = false;
    for (int step = 0; step < 10; ++step)
    {
      const double w = step / 10.0;
      const Eigen::Isometry3d& a = traffic.T_world_left[i];
      const Eigen::Isometry3d& b = traffic.T_world_left[i + 1];
      const double t = (1.0 - w) * traffic.times[i] + w * traffic.times[i + 1];
      for (const double x : { 0.0, options.camera.baseline })
      {
        const Eigen::Vector3d c = (1.0 - w) * (a * Eigen::Vector3d(x, 0, 0)) + w * (b * Eigen::Vector3d(x, 0, 0));
        const double clearance = trafficClearance(traffic.traffic, t, c.head<2>());
        EXPECT_GE(clearance, params.min_clearance - 1e-9) << "frame " << i << " step " << step;
        nearest = std::min(nearest, clearance);
      }
    }
    for (const TrafficCar& car : traffic.traffic)
    {
      const auto placement = placeTrafficCar(car, traffic.times[i]);
      if (!placement)
        continue;
      const Eigen::Vector2d centre = 0.5 * (placement->lo + placement->hi);
      const Eigen::Vector3d seen = traffic.T_world_left[i].inverse() * Eigen::Vector3d(centre.x(), centre.y(), 0.7);
      car_ahead = car_ahead || (seen.z() > 2.0 && seen.z() < 80.0 && std::abs(seen.x()) < seen.z());
    }
    frames_with_a_car_ahead += car_ahead ? 1 : 0;
  }
  EXPECT_LT(nearest, 5.0) << "m: cars pass close by";
  EXPECT_GT(frames_with_a_car_ahead, traffic.T_world_left.size() / 2);
  EXPECT_NO_THROW(makeSyntheticWorld(options, traffic)) << "the world's own clearance check";

  const SyntheticTrajectory again = makeScenarioTrajectory("traffic", options);
  ASSERT_EQ(again.traffic.size(), traffic.traffic.size());
  for (std::size_t k = 0; k < again.traffic.size(); ++k)
    EXPECT_EQ(again.traffic[k].start, traffic.traffic[k].start) << "deterministic";
}

// Frames of the traffic scenario differ from the street's only where a car is; a frame renders the
// same twice.
TEST(SyntheticTraffic, TheScenarioRendersTheStreetWithItsCars)
{
  const SyntheticSequenceOptions options = smallOptions(120);
  const SyntheticTrajectory street = makeScenarioTrajectory("street", options);
  const SyntheticTrajectory traffic = makeScenarioTrajectory("traffic", options);
  const SyntheticWorld town = makeSyntheticWorld(options, street);
  std::size_t frames_with_cars = 0;
  for (std::size_t i = 0; i < street.T_world_left.size(); i += 10)
  {
    cv::Mat street_left, street_right, traffic_left, traffic_right, again_left, again_right;
    renderSyntheticFrame(town, options, street, i, street_left, street_right);
    renderSyntheticFrame(town, options, traffic, i, traffic_left, traffic_right);
    renderSyntheticFrame(town, options, traffic, i, again_left, again_right);
    EXPECT_EQ(cv::norm(traffic_left, again_left, cv::NORM_INF), 0.0);
    cv::Mat changed;
    cv::absdiff(street_left, traffic_left, changed);
    const double fraction = cv::countNonZero(changed > 12) / static_cast<double>(changed.total());
    EXPECT_LT(fraction, 0.6) << "frame " << i;
    frames_with_cars += fraction > 0.002 ? 1 : 0;
  }
  EXPECT_GE(frames_with_cars, 3u) << "of 12 frames";
}

// The truck scenario: one box truck, clear of both cameras, crossing just in front of the drive so
// that at its frame it covers most of the view (the default 1241 x 376 px camera).
TEST(SyntheticTraffic, TheTruckCrossesJustInFrontAndFillsMostOfTheView)
{
  SyntheticSequenceOptions options;
  const SyntheticTrajectory street = makeScenarioTrajectory("street", options);
  const SyntheticTrajectory truck = makeScenarioTrajectory("truck", options);
  ASSERT_EQ(truck.traffic.size(), 1u);
  EXPECT_GE(truck.traffic[0].shape.length, 11.0);
  EXPECT_GE(truck.traffic[0].shape.roof, 3.6);
  ASSERT_EQ(truck.T_world_left.size(), street.T_world_left.size());
  EXPECT_TRUE(truck.T_world_left.back().matrix() == street.T_world_left.back().matrix()) << "the street's drive";
  EXPECT_NO_THROW(makeSyntheticWorld(options, truck)) << "the world's own clearance check";

  // The frame where the truck's middle is nearest the camera's axis, in front of it.
  std::size_t frame = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < truck.T_world_left.size(); ++i)
  {
    const auto placement = placeTrafficCar(truck.traffic[0], truck.times[i]);
    if (!placement)
      continue;
    const Eigen::Vector2d centre = 0.5 * (placement->lo + placement->hi);
    const Eigen::Vector3d seen = truck.T_world_left[i].inverse() * Eigen::Vector3d(centre.x(), centre.y(), 1.5);
    if (seen.z() > 0.0 && std::abs(seen.x()) < best)
    {
      best = std::abs(seen.x());
      frame = i;
    }
  }
  ASSERT_LT(best, 2.0) << "m: it crosses the camera's axis";
  const SyntheticWorld town = makeSyntheticWorld(options, street);
  cv::Mat street_left, street_right, truck_left, truck_right;
  renderSyntheticFrame(town, options, street, frame, street_left, street_right);
  renderSyntheticFrame(town, options, truck, frame, truck_left, truck_right);
  cv::Mat changed;
  cv::absdiff(street_left, truck_left, changed);
  const double fraction = cv::countNonZero(changed > 12) / static_cast<double>(changed.total());
  std::cout << "[          ] frame " << frame << ": " << 100.0 * fraction << " % of the pixels changed\n";
  EXPECT_GT(fraction, 0.6) << "frame " << frame;

  const TrafficCar again = makeScenarioTrajectory("truck", options).traffic.at(0);
  EXPECT_EQ(again.start, truck.traffic[0].start) << "deterministic";
  // A drive that ends before it reaches a corner leaves the truck no place.
  options.frames = 30;
  EXPECT_THROW(makeScenarioTrajectory("truck", options), std::runtime_error);
}

}  // namespace
}  // namespace msd_vo

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
