// The gyro integrator of the IMU-aided motion prediction (issue 13): integration against closed
// forms, the camera <- IMU rotation and the time offset, the bias estimate, and every kind of bad
// sample (rejected or bridged, with the reason), without images.

#include "msd_vo/core/gyro_prediction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace msd_vo
{
namespace
{

constexpr double kRate = 200.0;  // [Hz]

double angleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b)
{
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

ImuParams enabled()
{
  ImuParams p;
  p.enabled = true;
  return p;
}

/// The camera of the KITTI-like set-ups: IMU x forward, y left, z up; camera x right, y down, z forward.
Eigen::Quaterniond opticalFromBody()
{
  Eigen::Matrix3d r;
  r << 0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0;
  return Eigen::Quaterniond(r);
}

/// Feeds rate(t) at kRate from t0 to t1 (IMU clock).
template <class RateFunction>
void feed(GyroIntegrator& gyro, double t0, double t1, RateFunction rate)
{
  const int n = static_cast<int>(std::lround((t1 - t0) * kRate));
  for (int k = 0; k <= n; ++k)
  {
    const double t = t0 + k / kRate;
    ASSERT_TRUE(gyro.addSample(t, rate(t)).accepted) << t;
  }
}

TEST(GyroIntegrator, ConstantRateGivesTheExactRotationInTheCameraFrame)
{
  GyroIntegrator gyro(enabled());
  gyro.setCameraFromImu(opticalFromBody());
  const Eigen::Vector3d rate(0.3, -0.2, 2.1);  // [rad/s], IMU frame
  feed(gyro, 0.0, 1.0, [&](double) -> Eigen::Vector3d { return rate; });
  const GyroRotation r = gyro.rotationBetween(0.2, 0.3137);  // not on the sample grid
  ASSERT_TRUE(r.valid) << r.reason;
  const Eigen::Quaterniond imu(Eigen::AngleAxisd(rate.norm() * 0.1137, rate.normalized()));
  const Eigen::Quaterniond expected = opticalFromBody() * imu * opticalFromBody().conjugate();
  EXPECT_LT(angleBetween(r.rotation, expected), 1e-12);
  EXPECT_EQ(r.samples, 22);  // 0.205 ... 0.31
  // A yaw (IMU z, up) to the left is a rotation about the camera's -y (y points down).
  GyroIntegrator yaw(enabled());
  yaw.setCameraFromImu(opticalFromBody());
  feed(yaw, 0.0, 0.2, [](double) { return Eigen::Vector3d(0.0, 0.0, 1.0); });
  const GyroRotation y = yaw.rotationBetween(0.0, 0.1);
  ASSERT_TRUE(y.valid);
  EXPECT_LT(angleBetween(y.rotation, Eigen::Quaterniond(Eigen::AngleAxisd(0.1, -Eigen::Vector3d::UnitY()))), 1e-12);
}

TEST(GyroIntegrator, RateChangingLinearlyAboutOneAxisIsIntegratedExactly)
{
  // Trapezoid rule on a linear rate: exact. angle(t) = 0.5 * a * t^2 + w0 * t.
  GyroIntegrator gyro(enabled());
  gyro.setCameraFromImu(Eigen::Quaterniond::Identity());
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  const double w0 = 0.4;
  const double a = 9.0;  // [rad/s^2]: 0 -> 120 deg/s in 0.2 s
  feed(gyro, 0.0, 1.0, [&](double t) -> Eigen::Vector3d { return axis * (w0 + a * t); });
  const auto angle = [&](double t) { return w0 * t + 0.5 * a * t * t; };
  const GyroRotation r = gyro.rotationBetween(0.31, 0.41);
  ASSERT_TRUE(r.valid);
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(angle(0.41) - angle(0.31), axis));
  EXPECT_LT(angleBetween(r.rotation, expected), 1e-12);
}

TEST(GyroIntegrator, RotatingAxisConvergesWithTheSampleRate)
{
  // Coning: rate about an axis that turns; the error of a second-order integrator drops ~4x when
  // the sample rate doubles (checked against a 4 kHz reference).
  const auto rate = [](double t) -> Eigen::Vector3d { return Eigen::Vector3d(std::cos(6.0 * t), std::sin(6.0 * t), 1.5); };
  const auto integrated = [&](double hz) {
    GyroIntegrator gyro(enabled());
    gyro.setCameraFromImu(Eigen::Quaterniond::Identity());
    const int n = static_cast<int>(hz);
    for (int k = 0; k <= n; ++k)
      gyro.addSample(k / hz, rate(k / hz));
    return gyro.rotationBetween(0.2, 0.5).rotation;
  };
  const Eigen::Quaterniond reference = integrated(4000.0);
  const double e100 = angleBetween(integrated(100.0), reference);
  const double e200 = angleBetween(integrated(200.0), reference);
  EXPECT_LT(e200, 1e-4);
  EXPECT_GT(e100 / e200, 3.0);
  EXPECT_LT(e100 / e200, 5.0);
}

TEST(GyroIntegrator, TimeOffsetShiftsTheImuClockOntoTheCameraClock)
{
  // The IMU clock runs 0.25 s ahead of the camera's: camera time = stamp - 0.25.
  const auto rate = [](double t) -> Eigen::Vector3d { return Eigen::Vector3d(0.0, 0.0, 2.0 * std::sin(3.0 * t)); };
  ImuParams p = enabled();
  p.time_offset = -0.25;
  GyroIntegrator shifted(p);
  shifted.setCameraFromImu(Eigen::Quaterniond::Identity());
  feed(shifted, 0.25, 1.25, [&](double t) -> Eigen::Vector3d { return rate(t - 0.25); });
  GyroIntegrator plain(enabled());
  plain.setCameraFromImu(Eigen::Quaterniond::Identity());
  feed(plain, 0.0, 1.0, rate);
  const GyroRotation a = shifted.rotationBetween(0.4, 0.5);
  const GyroRotation b = plain.rotationBetween(0.4, 0.5);
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_LT(angleBetween(a.rotation, b.rotation), 1e-12);
  EXPECT_GT(Eigen::AngleAxisd(b.rotation).angle(), 0.1);
}

TEST(GyroIntegrator, BiasIsLearntFromTheVisualRotationAndRemoved)
{
  const Eigen::Vector3d bias(0.01, -0.02, 0.015);  // [rad/s]
  const auto rate = [](double t) -> Eigen::Vector3d { return Eigen::Vector3d(0.2 * std::sin(2.0 * t), 0.1, 1.5 * std::cos(t)); };
  ImuParams p = enabled();
  p.bias_adaptation = 0.2;
  GyroIntegrator gyro(p);
  gyro.setCameraFromImu(opticalFromBody());
  GyroIntegrator truth(enabled());  // the true rotation: the same rates without the bias
  truth.setCameraFromImu(opticalFromBody());
  feed(gyro, 0.0, 6.0, [&](double t) -> Eigen::Vector3d { return rate(t) + bias; });
  feed(truth, 0.0, 6.0, rate);
  const double before = angleBetween(gyro.rotationBetween(5.0, 5.1).rotation, truth.rotationBetween(5.0, 5.1).rotation);
  EXPECT_GT(before, 0.002);  // |bias| * 0.1 s
  for (int frame = 0; frame < 50; ++frame)
  {
    const double t0 = 0.1 * frame;
    ASSERT_TRUE(gyro.updateBias(t0, t0 + 0.1, truth.rotationBetween(t0, t0 + 0.1).rotation)) << frame;
  }
  EXPECT_LT((gyro.bias() - bias).norm(), 1e-4) << gyro.bias().transpose();
  const double after = angleBetween(gyro.rotationBetween(5.0, 5.1).rotation, truth.rotationBetween(5.0, 5.1).rotation);
  EXPECT_LT(after, 1e-5);
}

TEST(GyroIntegrator, BiasStartsAsTheMeanOfTheObservationsThenForgetsSlowly)
{
  // The default weight 0.01: the first observation is taken whole, the first 100 are averaged,
  // later ones move the estimate by 1 % each.
  GyroIntegrator gyro(enabled());
  gyro.setCameraFromImu(Eigen::Quaterniond::Identity());
  const double bias = 0.01;  // [rad/s] on z
  feed(gyro, 0.0, 9.5, [&](double) -> Eigen::Vector3d { return Eigen::Vector3d(0.0, 0.0, 1.0 + bias); });
  const auto truth = [](double dt) { return Eigen::Quaterniond(Eigen::AngleAxisd(dt, Eigen::Vector3d::UnitZ())); };
  ASSERT_TRUE(gyro.updateBias(0.0, 0.1, truth(0.1)));
  EXPECT_NEAR(gyro.bias().z(), bias, 1e-6);
  // Observations alternating +-0.005 rad/s around the truth: the mean stays on it.
  for (int k = 1; k < 100; ++k)
  {
    const double t0 = 0.09 * k;  // overlapping frames: all within the 10 s the integrator keeps
    const double off = (k % 2 ? 1.0 : -1.0) * 0.005 * 0.1;
    ASSERT_TRUE(gyro.updateBias(t0, t0 + 0.1, truth(0.1 - off)));
  }
  EXPECT_NEAR(gyro.bias().z(), bias, 1e-4);
  // After that, one observation off by 0.01 rad/s moves the estimate by about 1 % of it.
  const double before = gyro.bias().z();
  ASSERT_TRUE(gyro.updateBias(9.2, 9.3, truth(0.1 - 0.01 * 0.1)));
  EXPECT_NEAR(gyro.bias().z() - before, 0.01 * 0.01, 2e-5);
  gyro.resetBias();
  EXPECT_EQ(gyro.bias(), Eigen::Vector3d::Zero());
}

TEST(GyroIntegrator, BiasIgnoresVisualRotationsThatDisagreeAndStaysBounded)
{
  ImuParams p = enabled();
  p.bias_adaptation = 1.0;
  p.max_bias = 0.05;
  GyroIntegrator gyro(p);
  gyro.setCameraFromImu(Eigen::Quaterniond::Identity());
  feed(gyro, 0.0, 1.0, [](double) { return Eigen::Vector3d(0.0, 0.0, 1.0); });
  // A visual rotation 3 deg off the gyro's (beyond bias_max_residual = 0.02 rad): not used.
  const Eigen::Quaterniond wrong(Eigen::AngleAxisd(0.1 + 0.0524, Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(gyro.updateBias(0.0, 0.1, wrong));
  EXPECT_EQ(gyro.bias(), Eigen::Vector3d::Zero());
  // 0.015 rad off (a bias of 0.15 rad/s): used, but held at max_bias.
  const Eigen::Quaterniond off(Eigen::AngleAxisd(0.1 - 0.015, Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(gyro.updateBias(0.0, 0.1, off));
  EXPECT_NEAR(gyro.bias().z(), 0.05, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Bad samples: each rejected (or bridged) with a reason

TEST(GyroIntegrator, NanInfiniteAndOutOfRangeSamplesAreRejectedWithTheReason)
{
  GyroIntegrator gyro(enabled());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ASSERT_TRUE(gyro.addSample(0.0, Eigen::Vector3d::Zero()).accepted);
  GyroSampleStatus s = gyro.addSample(0.005, Eigen::Vector3d(nan, 0.0, 0.0));
  EXPECT_FALSE(s.accepted);
  EXPECT_NE(s.reason.find("not finite"), std::string::npos) << s.reason;
  s = gyro.addSample(0.005, Eigen::Vector3d(0.0, inf, 0.0));
  EXPECT_FALSE(s.accepted);
  EXPECT_NE(s.reason.find("not finite"), std::string::npos) << s.reason;
  s = gyro.addSample(nan, Eigen::Vector3d::Zero());
  EXPECT_FALSE(s.accepted);
  EXPECT_NE(s.reason.find("stamp"), std::string::npos) << s.reason;
  s = gyro.addSample(0.005, Eigen::Vector3d(0.0, 0.0, -36.0));  // a saturated or corrupt sample
  EXPECT_FALSE(s.accepted);
  EXPECT_NE(s.reason.find("imu/max_rate"), std::string::npos) << s.reason;
  EXPECT_TRUE(gyro.addSample(0.005, Eigen::Vector3d(0.0, 0.0, 34.9)).accepted);
  EXPECT_EQ(gyro.size(), 2u);
}

TEST(GyroIntegrator, OutOfOrderAndRepeatedStampsAreRejected)
{
  GyroIntegrator gyro(enabled());
  ASSERT_TRUE(gyro.addSample(1.00, Eigen::Vector3d::Zero()).accepted);
  ASSERT_TRUE(gyro.addSample(1.01, Eigen::Vector3d::Zero()).accepted);
  GyroSampleStatus s = gyro.addSample(1.005, Eigen::Vector3d::Zero());
  EXPECT_FALSE(s.accepted);
  EXPECT_NE(s.reason.find("out of order"), std::string::npos) << s.reason;
  s = gyro.addSample(1.01, Eigen::Vector3d::Zero());
  EXPECT_FALSE(s.accepted);
  EXPECT_NE(s.reason.find("repeated stamp"), std::string::npos) << s.reason;
  EXPECT_EQ(gyro.size(), 2u);
  // More than 1 s back: the IMU clock restarted (a looping bag). The buffer starts again.
  s = gyro.addSample(0.0, Eigen::Vector3d::Zero());
  EXPECT_TRUE(s.accepted);
  EXPECT_NE(s.reason.find("went back"), std::string::npos) << s.reason;
  EXPECT_EQ(gyro.size(), 1u);
}

TEST(GyroIntegrator, RejectedSamplesInsideTheIntervalAreBridged)
{
  // Every fifth sample is NaN: the rate is interpolated across; still exact for a constant rate.
  GyroIntegrator gyro(enabled());
  gyro.setCameraFromImu(Eigen::Quaterniond::Identity());
  const Eigen::Vector3d rate(0.0, 1.0, 0.0);
  for (int k = 0; k <= 200; ++k)
  {
    const bool bad = k % 5 == 2;
    const Eigen::Vector3d w = bad ? Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()) : rate;
    EXPECT_EQ(gyro.addSample(k / kRate, w).accepted, !bad);
  }
  const GyroRotation r = gyro.rotationBetween(0.3, 0.4);
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_LT(angleBetween(r.rotation, Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()))), 1e-12);
}

TEST(GyroIntegrator, GapLongerThanTheBoundIsNotBridged)
{
  GyroIntegrator gyro(enabled());
  gyro.setCameraFromImu(Eigen::Quaterniond::Identity());
  feed(gyro, 0.0, 1.0, [](double) { return Eigen::Vector3d(0.0, 0.0, 1.0); });
  const GyroSampleStatus resumed = gyro.addSample(3.0, Eigen::Vector3d(0.0, 0.0, 1.0));  // 2 s without samples
  EXPECT_TRUE(resumed.accepted);
  EXPECT_NE(resumed.reason.find("not bridged"), std::string::npos) << resumed.reason;
  feed(gyro, 3.005, 4.0, [](double) { return Eigen::Vector3d(0.0, 0.0, 1.0); });
  const GyroRotation across = gyro.rotationBetween(0.95, 3.05);
  EXPECT_FALSE(across.valid);
  EXPECT_NE(across.reason.find("gap of 2"), std::string::npos) << across.reason;
  EXPECT_TRUE(gyro.rotationBetween(3.1, 3.2).valid);  // after the gap: fine again
  EXPECT_TRUE(gyro.rotationBetween(0.8, 0.9).valid);  // and before it
}

TEST(GyroIntegrator, SamplesThatStopOrHaveNotStartedGiveNoRotation)
{
  GyroIntegrator gyro(enabled());
  EXPECT_FALSE(gyro.rotationBetween(0.0, 0.1).valid);
  EXPECT_NE(gyro.rotationBetween(0.0, 0.1).reason.find("rotation into the camera"), std::string::npos);
  gyro.setCameraFromImu(Eigen::Quaterniond::Identity());
  EXPECT_NE(gyro.rotationBetween(0.0, 0.1).reason.find("no gyro samples"), std::string::npos);
  feed(gyro, 1.0, 2.0, [](double) { return Eigen::Vector3d(0.0, 0.0, 1.0); });
  // Stopped: the last sample at 2.0, the frame at 2.5.
  const GyroRotation stopped = gyro.rotationBetween(2.4, 2.5);
  EXPECT_FALSE(stopped.valid);
  EXPECT_NE(stopped.reason.find("stopped 0.5 s before"), std::string::npos) << stopped.reason;
  // Within max_gap (0.1 s) of the end the last rate is held.
  const GyroRotation held = gyro.rotationBetween(1.95, 2.05);
  ASSERT_TRUE(held.valid) << held.reason;
  EXPECT_LT(angleBetween(held.rotation, Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()))), 1e-12);
  // Not started yet at the previous frame.
  const GyroRotation early = gyro.rotationBetween(0.5, 1.1);
  EXPECT_FALSE(early.valid);
  EXPECT_NE(early.reason.find("start 0.5 s after"), std::string::npos) << early.reason;
}

TEST(GyroIntegrator, MemoryStaysBoundedWithoutFrames)
{
  GyroIntegrator gyro(enabled());
  for (int k = 0; k < 20000; ++k)  // 100 s at 200 Hz, no frame ever asks for them
    gyro.addSample(k / kRate, Eigen::Vector3d::Zero());
  EXPECT_LE(gyro.size(), 2002u);  // 10 s
  gyro.discardBefore(99.0);
  EXPECT_LE(gyro.size(), 201u);
}

TEST(ImuParams, DefaultsAreValidAndOffByDefault)
{
  EXPECT_EQ(ImuParams().validate(), "");
  EXPECT_FALSE(ImuParams().enabled);
  ImuParams p;
  p.max_gap = 0.0;
  EXPECT_NE(p.validate().find("imu/max_gap"), std::string::npos);
  EXPECT_STREQ(toString(PredictionSource::Imu), "imu");
  EXPECT_STREQ(toString(PredictionSource::ConstantVelocity), "constant_velocity");
}

}  // namespace
}  // namespace msd_vo

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
