// The synthetic IMU and the IMU files (issue 13): the continuous motion of each scenario against
// its frames and its own derivatives, the exact gyro against the frame rotations, the noise model,
// imu.txt and the KITTI raw oxts/ reader (with MSD_VO_DATA), the scenarios' registry.

#include "msd_vo/core/gyro_prediction.h"
#include "msd_vo/dataset/imu_data.h"
#include "msd_vo/dataset/kitti_sequence.h"
#include "msd_vo/dataset/pose_file.h"
#include "msd_vo/dataset/synthetic_sequence.h"
#include "msd_vo/sim/planned_motion.h"
#include "msd_vo/sim/scenarios.h"

#include "temporary_folder.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{

constexpr double kDeg = M_PI / 180.0;

SyntheticSequenceOptions smallOptions(int frames)
{
  SyntheticSequenceOptions o;
  o.frames = frames;
  return o;
}

double angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b)
{
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

SyntheticImuParams perfectImu()
{
  SyntheticImuParams p;
  p.gyro_noise_density = p.gyro_bias_random_walk = p.gyro_bias_sigma = 0.0;
  p.accel_noise_density = p.accel_bias_random_walk = p.accel_bias_sigma = 0.0;
  return p;
}

class ScenarioMotion : public ::testing::TestWithParam<std::string>
{
};

TEST_P(ScenarioMotion, MatchesItsFramesAndItsOwnDerivatives)
{
  const SyntheticTrajectory trajectory = makeScenarioTrajectory(GetParam(), smallOptions(300));
  ASSERT_TRUE(trajectory.motion);
  const SyntheticMotion& motion = *trajectory.motion;
  for (std::size_t i = 0; i < trajectory.times.size(); ++i)
  {
    const MotionState s = motion.stateAt(trajectory.times[i]);
    Eigen::Isometry3d left = s.T_world_body;
    left.linear() = s.T_world_body.linear() * bodyFromCamera();
    EXPECT_LT((left.translation() - trajectory.T_world_left[i].translation()).norm(), 1e-9) << i;
    EXPECT_LT(angle(left.linear(), trajectory.T_world_left[i].linear()), 1e-9) << i;
  }
  // Rates, velocity and acceleration against central differences of the motion itself (1 ms).
  const double h = 1e-3;
  double worst_rate = 0.0, worst_velocity = 0.0, worst_acceleration = 0.0;
  for (double t = 0.0237; t < trajectory.times.back(); t += 0.0731)
  {
    const MotionState a = motion.stateAt(t - h);
    const MotionState s = motion.stateAt(t);
    const MotionState b = motion.stateAt(t + h);
    const Eigen::AngleAxisd turn(a.T_world_body.linear().transpose() * b.T_world_body.linear());
    const Eigen::Vector3d rate = turn.angle() * turn.axis() / (2.0 * h);
    worst_rate = std::max(worst_rate, (rate - s.angular_velocity).norm());
    const Eigen::Vector3d velocity = (b.T_world_body.translation() - a.T_world_body.translation()) / (2.0 * h);
    worst_velocity = std::max(worst_velocity, (velocity - s.velocity).norm());
    worst_acceleration = std::max(worst_acceleration, ((b.velocity - a.velocity) / (2.0 * h) - s.acceleration).norm());
  }
  EXPECT_LT(worst_rate, 2e-3) << GetParam();        // [rad/s]
  EXPECT_LT(worst_velocity, 2e-3) << GetParam();    // [m/s]
  // [m/s^2]: the street's arc length is a spline over its 2 ms speed steps, its acceleration jumps
  // at the knots; the planned motions are smooth.
  EXPECT_LT(worst_acceleration, GetParam() == "street" ? 0.15 : 0.01) << GetParam();
}

TEST_P(ScenarioMotion, ExactGyroIntegratesToTheFrameRotations)
{
  const SyntheticTrajectory trajectory = makeScenarioTrajectory(GetParam(), smallOptions(200));
  const std::vector<ImuSample> samples =
      synthesizeImu(*trajectory.motion, trajectory.times.back(), perfectImu(), 7);
  ASSERT_EQ(samples.size(), 200u * 20u - 19u);  // 0 .. 19.9 s at 200 Hz
  ImuParams p;
  p.enabled = true;
  GyroIntegrator gyro(p);
  gyro.setCameraFromImu(Eigen::Quaterniond(syntheticCameraFromImu().linear()));
  const std::vector<Eigen::Isometry3d> truth = trajectory.groundTruth();
  double worst = 0.0, largest = 0.0;
  std::size_t next = 0;
  for (std::size_t i = 1; i < truth.size(); ++i)
  {
    for (; next < samples.size() && samples[next].stamp <= trajectory.times[i] + 1e-9; ++next)
      ASSERT_TRUE(gyro.addSample(samples[next].stamp, samples[next].gyro).accepted);
    const GyroRotation r = gyro.rotationBetween(trajectory.times[i - 1], trajectory.times[i]);
    ASSERT_TRUE(r.valid) << r.reason;
    const Eigen::Matrix3d expected = (truth[i - 1].inverse() * truth[i]).linear();
    worst = std::max(worst, angle(r.rotation.toRotationMatrix(), expected));
    largest = std::max(largest, Eigen::AngleAxisd(expected).angle());
  }
  EXPECT_LT(worst, 5e-5) << GetParam() << ": largest frame rotation " << largest / kDeg << " deg";
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ScenarioMotion,
                         ::testing::Values("street", "fast_turns", "handheld", "turns", "highway"));

TEST(SyntheticImu, ScenariosTurnAsTheySay)
{
  const auto peak = [](const std::string& name, int axis) {
    const SyntheticTrajectory t = makeScenarioTrajectory(name, smallOptions(300));
    double largest = 0.0;
    for (double s = 0.0; s < t.times.back(); s += 0.005)
      largest = std::max(largest, std::abs(t.motion->stateAt(s).angular_velocity[axis]));
    return largest / kDeg;
  };
  EXPECT_GT(peak("fast_turns", 2), 120.0);  // yaw rate [deg/s]
  EXPECT_LT(peak("street", 2), 40.0);
  EXPECT_GT(peak("handheld", 0), 20.0);  // roll shake
  EXPECT_GT(peak("handheld", 1), 30.0);  // pitch shake
  EXPECT_GT(peak("turns", 2), 55.0);     // 60 deg/s at an intersection
  EXPECT_LT(peak("turns", 2), 65.0);
  EXPECT_LT(peak("highway", 2), 45.0);   // an exit in 4 s
  EXPECT_THROW(makeScenarioTrajectory("motorway", smallOptions(10)), std::invalid_argument);
  try
  {
    makeScenarioTrajectory("motorway", smallOptions(10));
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("fast_turns"), std::string::npos) << e.what();
  }
  ASSERT_NE(findSyntheticScenario("street"), nullptr);
  EXPECT_EQ(syntheticScenarios().front().name, "street");
}

TEST(SyntheticImu, HighwayHasItsOpenRoadsideAndTheOthersKeepTheTown)
{
  const SyntheticSequenceOptions defaults;
  const SyntheticSequenceOptions highway = applyScenario("highway", defaults);
  EXPECT_EQ(highway.town.parked_car_probability, 0.0);
  EXPECT_GT(highway.town.max_setback, defaults.town.max_setback);
  EXPECT_GT(highway.town.road_half_width, defaults.town.road_half_width);
  for (const char* name : { "street", "fast_turns", "handheld", "turns" })
  {
    const SyntheticSequenceOptions o = applyScenario(name, defaults);
    EXPECT_EQ(o.town.parked_car_probability, defaults.town.parked_car_probability) << name;
    EXPECT_EQ(o.town.max_setback, defaults.town.max_setback) << name;
  }
  EXPECT_THROW(applyScenario("motorway", defaults), std::invalid_argument);
}

TEST(SyntheticImu, ExposureScenarioStepsTheBrightnessOfTheStreet)
{
  SyntheticSequenceOptions defaults = smallOptions(30);
  for (std::size_t i = 0; i < 30; ++i)
    EXPECT_EQ(frameExposure(defaults, i), 1.0) << i;  // exactly: the default images stay byte-identical
  const SyntheticSequenceOptions steps = applyScenario("exposure", defaults);
  EXPECT_EQ(steps.photometric.exposure_step, 0.3);
  std::map<double, int> seen;
  for (std::size_t i = 0; i < 30; ++i)
    ++seen[std::round(100.0 * frameExposure(steps, i)) / 100.0];
  EXPECT_EQ(seen.size(), 3U);
  EXPECT_GT(seen[0.7], 3);
  EXPECT_GT(seen[1.0], 3);
  EXPECT_GT(seen[1.3], 3);
  // the drive is the street's, and the brightness of a rendered frame follows its exposure
  const SyntheticTrajectory street = makeScenarioTrajectory("street", defaults);
  const SyntheticTrajectory exposure = makeScenarioTrajectory("exposure", steps);
  ASSERT_EQ(street.T_world_left.size(), exposure.T_world_left.size());
  EXPECT_TRUE(street.T_world_left.back().isApprox(exposure.T_world_left.back(), 0.0));
  const SyntheticWorld world = makeSyntheticWorld(defaults, street);
  cv::Mat plain_left, plain_right, stepped_left, stepped_right;
  for (std::size_t i = 0; i < 30; ++i)
  {
    if (std::abs(frameExposure(steps, i) - 1.3) > 1e-9)
      continue;
    renderSyntheticFrame(world, defaults, street, i, plain_left, plain_right);
    renderSyntheticFrame(world, steps, street, i, stepped_left, stepped_right);
    EXPECT_GT(cv::mean(stepped_left)[0], 1.15 * cv::mean(plain_left)[0]) << i;
    EXPECT_GT(cv::mean(stepped_right)[0], 1.15 * cv::mean(plain_right)[0]) << i;
    break;
  }
  SyntheticSequenceOptions bad = defaults;
  bad.photometric.exposure_step = 0.6;
  EXPECT_NE(bad.validate().find("exposure_step"), std::string::npos) << bad.validate();
}

TEST(SyntheticImu, AtRestTheGyroReadsZeroAndTheAccelerometerGravity)
{
  // The default street stops once (frames that repeat their pose).
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(smallOptions(300));
  ASSERT_GT(trajectory.stationary_frames, 5u);
  int still = 0;
  for (std::size_t i = 1; i + 1 < trajectory.times.size(); ++i)
  {
    if (!(trajectory.T_world_left[i - 1].matrix() == trajectory.T_world_left[i + 1].matrix()))
      continue;
    const MotionState s = trajectory.motion->stateAt(trajectory.times[i]);
    EXPECT_EQ(s.angular_velocity.norm(), 0.0) << i;
    const Eigen::Vector3d gravity = s.T_world_body.linear().transpose() * Eigen::Vector3d(0.0, 0.0, kSyntheticGravity);
    EXPECT_LT((s.specificForce() - gravity).norm(), 1e-9) << i;
    ++still;
  }
  EXPECT_GT(still, 5);
}

/// Standing still and level at the origin.
class Still : public SyntheticMotion
{
public:
  MotionState stateAt(double) const override
  {
    return MotionState();
  }
};

TEST(SyntheticImu, NoiseHasTheStatedDensityAndIsSeeded)
{
  SyntheticImuParams p;  // the defaults: 0.005 rad/s/sqrt(Hz), 0.05 m/s^2/sqrt(Hz) at 200 Hz
  p.gyro_bias_random_walk = p.accel_bias_random_walk = 0.0;
  const std::vector<ImuSample> a = synthesizeImu(Still(), 100.0, p, 3);
  ASSERT_EQ(a.size(), 20001u);
  Eigen::Vector3d mean_w = Eigen::Vector3d::Zero(), mean_a = Eigen::Vector3d::Zero();
  for (const ImuSample& s : a)
  {
    mean_w += s.gyro / a.size();
    mean_a += s.accel / a.size();
  }
  Eigen::Vector3d var_w = Eigen::Vector3d::Zero(), var_a = Eigen::Vector3d::Zero();
  for (const ImuSample& s : a)
  {
    var_w += (s.gyro - mean_w).cwiseAbs2() / (a.size() - 1);
    var_a += (s.accel - mean_a).cwiseAbs2() / (a.size() - 1);
  }
  for (int k = 0; k < 3; ++k)
  {
    EXPECT_NEAR(std::sqrt(var_w[k]), 0.005 * std::sqrt(200.0), 0.003) << k;  // 0.0707 rad/s per sample
    EXPECT_NEAR(std::sqrt(var_a[k]), 0.05 * std::sqrt(200.0), 0.03) << k;    // 0.707 m/s^2
  }
  // The turn-on bias is in the mean; the accelerometer reads +g on z.
  EXPECT_GT(mean_w.norm(), 1e-4);
  EXPECT_NEAR(mean_a.z(), kSyntheticGravity, 0.2);
  // Same seed, same numbers; another seed, others.
  const std::vector<ImuSample> again = synthesizeImu(Still(), 100.0, p, 3);
  const std::vector<ImuSample> other = synthesizeImu(Still(), 100.0, p, 4);
  EXPECT_EQ(again[777].gyro, a[777].gyro);
  EXPECT_NE(other[777].gyro, a[777].gyro);
  // The bias random walk: after 100 s of 4e-5 rad/s^2/sqrt(Hz) the bias moved by ~4e-4 rad/s.
  SyntheticImuParams walk;
  walk.gyro_noise_density = walk.gyro_bias_sigma = 0.0;
  const std::vector<ImuSample> w = synthesizeImu(Still(), 100.0, walk, 5);
  EXPECT_GT((w.back().gyro - w.front().gyro).norm(), 4e-5);
  EXPECT_LT((w.back().gyro - w.front().gyro).norm(), 4e-3);
}

TEST(ImuFile, RoundTripsAndNamesBadLines)
{
  test::TemporaryFolder folder;
  std::vector<ImuSample> samples(3);
  for (int i = 0; i < 3; ++i)
  {
    samples[i].stamp = 0.005 * i;
    samples[i].gyro = Eigen::Vector3d(0.1 * i, -0.25, 3.0e-5);
    samples[i].accel = Eigen::Vector3d(0.5, -0.125, 9.80665);
  }
  writeImuFile(folder / "imu.txt", samples, "test frame");
  const std::vector<ImuSample> read = readImuFile(folder / "imu.txt");
  ASSERT_EQ(read.size(), 3u);
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(read[i].stamp, samples[i].stamp, 1e-12);
    EXPECT_LT((read[i].gyro - samples[i].gyro).norm(), 1e-9);
    EXPECT_LT((read[i].accel - samples[i].accel).norm(), 1e-8);
  }
  // Gyro only; NaN is read as such (the odometry rejects it).
  const std::vector<ImuSample> short_lines = readImuFile(folder.write("gyro.txt", "# t wx wy wz\n0 1 2 3\n0.1 nan 0 0\n"));
  ASSERT_EQ(short_lines.size(), 2u);
  EXPECT_TRUE(std::isnan(short_lines[0].accel.x()));
  EXPECT_TRUE(std::isnan(short_lines[1].gyro.x()));
  const auto message = [](const std::string& path) {
    try
    {
      readImuFile(path);
    }
    catch (const std::runtime_error& e)
    {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(folder.write("bad.txt", "0 1 2 3\n0.1 1 2\n")).find("bad.txt:2"), std::string::npos);
  EXPECT_NE(message(folder.write("word.txt", "0 1 2 x\n")).find("word.txt:1: 'x' is not a number"), std::string::npos);
  EXPECT_NE(message(folder / "missing.txt").find("missing.txt"), std::string::npos);
  EXPECT_NE(message(folder.write("empty.txt", "# nothing\n")).find("no IMU samples"), std::string::npos);
}

TEST(ImuFile, SyntheticSequenceWritesImuAndItsTransformOnlyWhenAsked)
{
  test::TemporaryFolder folder;
  SyntheticSequenceOptions o;
  o.width = 64;
  o.height = 32;
  o.camera.cx = 31.5;
  o.camera.cy = 15.5;
  o.frames = 3;
  writeSyntheticSequence(folder / "plain", o);
  EXPECT_FALSE(std::ifstream(folder / "plain/imu.txt").good());
  EXPECT_FALSE(readImuToCamera(folder / "plain/calib.txt").has_value());
  o.imu.enabled = true;
  writeSyntheticSequence(folder / "imu", o, makeScenarioTrajectory("fast_turns", o), false, {});
  const std::vector<ImuSample> samples = readImuFile(folder / "imu/imu.txt");
  EXPECT_EQ(samples.size(), 41u);  // 0 .. 0.2 s at 200 Hz
  const std::optional<Eigen::Isometry3d> camera_from_imu = readImuToCamera(folder / "imu/calib.txt");
  ASSERT_TRUE(camera_from_imu.has_value());
  // IMU x (forward) is the camera's z, IMU y (left) the camera's -x, IMU z (up) the camera's -y.
  EXPECT_LT((camera_from_imu->linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_LT((camera_from_imu->linear() * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((camera_from_imu->linear() * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // --force without the IMU removes the old imu.txt: no stale samples next to new images.
  o.imu.enabled = false;
  writeSyntheticSequence(folder / "imu", o, true);
  EXPECT_FALSE(std::ifstream(folder / "imu/imu.txt").good());
}

std::string dataFolder()
{
  const char* folder = std::getenv("MSD_VO_DATA");
  return folder ? std::string(folder) : std::string();
}

TEST(KittiOxts, ReadsTheClipsGyroOnTheImageClock)
{
  const std::string data = dataFolder();
  if (data.empty())
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data)";
  const std::string clip = data + "/kitti_raw_0001";
  const std::vector<ImuSample> samples = readKittiOxts(clip + "/oxts");
  const std::vector<double> times = readKittiTimes(clip + "/times.txt");
  ASSERT_EQ(samples.size(), times.size());
  for (std::size_t i = 0; i < samples.size(); ++i)
    EXPECT_NEAR(samples[i].stamp, times[i], 0.01) << i;  // one packet per image, within 10 ms
  // Packet 0: wx, wy, wz are fields 18-20, ax .. az fields 12-14 (dataformat.txt).
  EXPECT_NEAR(samples[0].gyro.z(), -0.017909034508194, 1e-15);
  EXPECT_NEAR(samples[0].gyro.x(), 0.0090951755733632, 1e-15);
  EXPECT_NEAR(samples[0].accel.z(), 10.209865300506, 1e-12);
}

TEST(KittiOxts, TrImuToCam0IsTheCalibrationChain)
{
  const std::string data = dataFolder();
  if (data.empty())
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data)";
  const std::string clip = data + "/kitti_raw_0001";
  const std::optional<Eigen::Isometry3d> given = readImuToCamera(clip + "/calib.txt");
  ASSERT_TRUE(given.has_value());
  // cam0 (rectified) <- velo <- imu from calib_raw: R_rect_00 * [R T]_velo_to_cam * [R T]_imu_to_velo.
  const auto readRt = [](const std::string& path) {
    std::ifstream in(path);
    std::string line;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    while (std::getline(in, line))
    {
      std::istringstream values(line.substr(line.find(':') + 1));
      if (line.rfind("R:", 0) == 0)
        for (int k = 0; k < 9; ++k)
          values >> t.matrix()(k / 3, k % 3);
      if (line.rfind("T:", 0) == 0)
        for (int k = 0; k < 3; ++k)
          values >> t.matrix()(k, 3);
    }
    return t;
  };
  Eigen::Isometry3d rect = Eigen::Isometry3d::Identity();
  {
    std::ifstream in(clip + "/calib_raw/calib_cam_to_cam.txt");
    std::string line;
    while (std::getline(in, line))
    {
      if (line.rfind("R_rect_00:", 0) != 0)
        continue;
      std::istringstream values(line.substr(10));
      for (int k = 0; k < 9; ++k)
        values >> rect.matrix()(k / 3, k % 3);
    }
  }
  const Eigen::Isometry3d chain = rect * readRt(clip + "/calib_raw/calib_velo_to_cam.txt") *
                                  readRt(clip + "/calib_raw/calib_imu_to_velo.txt");
  EXPECT_LT(angle(given->linear(), chain.linear()), 1e-4);
  EXPECT_LT((given->translation() - chain.translation()).norm(), 1e-3);
}

}  // namespace
}  // namespace msd_vo

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
