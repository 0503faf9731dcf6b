// The rules of the node's /diagnostics report (OdometryHealth), without a ROS master: each level
// from a planted sequence of events, with the clock given by the test.

#include "msd_vo/ros/odometry_health.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace msd_vo
{
namespace
{

DiagnosticsParams testParams()
{
  DiagnosticsParams p;
  p.window = 10;
  p.error_after = 3.0;
  p.stale_after = 2.0;
  p.time_budget_ms = 20.0;
  return p;
}

void processGood(OdometryHealth& health, double& now, int frames, double ms = 10.0)
{
  for (int i = 0; i < frames; ++i)
  {
    now += 0.1;
    health.recordProcessed(now, false, "", ms, 0.25, 0.5);
  }
}

TEST(OdometryHealth, StaleBeforeTheFirstSet)
{
  const OdometryHealth health(testParams());
  const HealthStatus s = health.tracking(100.0);
  EXPECT_EQ(s.level, HealthLevel::Stale);
  EXPECT_EQ(s.message, "no stereo set received yet");
  EXPECT_EQ(health.processingTime().level, HealthLevel::Ok);
}

TEST(OdometryHealth, OkWhileEveryFrameIsTracked)
{
  OdometryHealth health(testParams());
  double now = 0.0;
  processGood(health, now, 25);
  const HealthStatus s = health.tracking(now + 0.05);
  EXPECT_EQ(s.level, HealthLevel::Ok);
  EXPECT_EQ(s.message, "tracking");
  EXPECT_EQ(health.processedTotal(), 25);
  EXPECT_EQ(health.framesInWindow(), 10);
  EXPECT_DOUBLE_EQ(health.disparityOffsetPx(), 0.25);
  EXPECT_DOUBLE_EQ(health.rightScalePx(), 0.5);
}

TEST(OdometryHealth, LostFramesWarnUntilTheyLeaveTheWindow)
{
  OdometryHealth health(testParams());
  double now = 0.0;
  processGood(health, now, 5);
  now += 0.1;
  health.recordProcessed(now, true, "too_few_corners: 3 corners", 10.0, 0.0, 0.0);
  now += 0.1;
  health.recordProcessed(now, true, "too_few_matches: 2 matches", 10.0, 0.0, 0.0);
  HealthStatus s = health.tracking(now);
  EXPECT_EQ(s.level, HealthLevel::Warn);
  EXPECT_EQ(s.message, "2 of the last 7 frames lost (last: too_few_matches: 2 matches)");
  EXPECT_EQ(health.lostTotal(), 2);

  processGood(health, now, 9);  // the second lost frame is still the oldest of the 10
  EXPECT_EQ(health.tracking(now).level, HealthLevel::Warn);
  EXPECT_EQ(health.lostInWindow(), 1);
  processGood(health, now, 1);
  s = health.tracking(now);
  EXPECT_EQ(s.level, HealthLevel::Ok) << s.message;
  EXPECT_EQ(health.lostTotal(), 2);  // the totals keep them
}

TEST(OdometryHealth, RejectedInputWarnsThenIsAnErrorAfterErrorAfter)
{
  OdometryHealth health(testParams());
  double now = 0.0;
  processGood(health, now, 3);
  const std::string reason = "right camera_info: baseline -P[3]/P[0] = 0 m must be > 0";
  for (int i = 0; i < 29; ++i)  // 29 rejected sets: the first is 2.8 s before the last
  {
    now += 0.1;
    health.recordRejected(now, reason);
  }
  HealthStatus s = health.tracking(now);
  EXPECT_EQ(s.level, HealthLevel::Warn) << s.message;
  EXPECT_NE(s.message.find(reason), std::string::npos) << s.message;

  now += 0.3;  // the first rejection is now 3.1 s old
  health.recordRejected(now, reason);
  s = health.tracking(now);
  EXPECT_EQ(s.level, HealthLevel::Error) << s.message;
  EXPECT_EQ(s.message, "every stereo set rejected for 3.1 s: " + reason);
  EXPECT_EQ(health.rejectedTotal(), 30);
  EXPECT_EQ(health.lastRejection(), reason);

  // one good set ends it
  processGood(health, now, 1);
  s = health.tracking(now);
  EXPECT_EQ(s.level, HealthLevel::Ok) << s.message;
}

TEST(OdometryHealth, StaleWhenTheInputStops)
{
  OdometryHealth health(testParams());
  double now = 0.0;
  processGood(health, now, 5);
  EXPECT_EQ(health.tracking(now + 2.0).level, HealthLevel::Ok);
  const HealthStatus s = health.tracking(now + 2.5);
  EXPECT_EQ(s.level, HealthLevel::Stale);
  EXPECT_EQ(s.message, "no stereo set for 2.5 s");
  // a stop after rejected sets is stale too (nothing arrives at all)
  health.recordRejected(now + 3.0, "empty image");
  EXPECT_EQ(health.tracking(now + 10.0).level, HealthLevel::Stale);
}

TEST(OdometryHealth, ProcessingTimeIsTheMedianAgainstTheBudget)
{
  OdometryHealth health(testParams());
  double now = 0.0;
  for (double ms : { 5.0, 7.0, 100.0, 9.0, 11.0 })
  {
    now += 0.1;
    health.recordProcessed(now, false, "", ms, 0.0, 0.0);
  }
  EXPECT_DOUBLE_EQ(health.medianProcessingMs(), 9.0);
  EXPECT_DOUBLE_EQ(health.maxProcessingMs(), 100.0);
  HealthStatus s = health.processingTime();
  EXPECT_EQ(s.level, HealthLevel::Ok);  // one slow frame does not warn
  EXPECT_EQ(s.message, "median 9.0 ms per set, max 100.0 ms");

  now += 0.1;
  health.recordProcessed(now, false, "", 13.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(health.medianProcessingMs(), 10.0);  // even count: mean of the middle two

  processGood(health, now, 10, 30.0);  // the window is now only 30 ms frames
  s = health.processingTime();
  EXPECT_EQ(s.level, HealthLevel::Warn);
  EXPECT_EQ(s.message, "median 30.0 ms per set is over the budget of 20.0 ms");
}

TEST(OdometryHealth, ANodeBusyAllTheTimeWarnsThatSetsAreDropped)
{
  OdometryHealth health(testParams());
  double now = 0.0;
  processGood(health, now, 10, 15.0);  // a set every 100 ms, 15 ms each: 15 % busy
  EXPECT_NEAR(health.busyShare(), 0.15, 1e-9);
  EXPECT_EQ(health.processingTime().level, HealthLevel::Ok);

  // Under the budget, but processed back to back (the camera is faster): the queue drops the rest.
  for (int i = 0; i < 10; ++i)
  {
    now += 0.019;
    health.recordProcessed(now, false, "", 19.0, 0.0, 0.0);
  }
  EXPECT_NEAR(health.busyShare(), 1.0, 1e-9);
  HealthStatus s = health.processingTime();
  EXPECT_EQ(s.level, HealthLevel::Warn);
  EXPECT_EQ(s.message, "median 19.0 ms per set, max 19.0 ms; busy 100 % of the time: sets that come more often "
                       "than every 19 ms are dropped by the subscriber queue");

  // Over the budget as well: both are said.
  for (int i = 0; i < 10; ++i)
  {
    now += 0.085;
    health.recordProcessed(now, false, "", 85.0, 0.0, 0.0);
  }
  s = health.processingTime();
  EXPECT_EQ(s.level, HealthLevel::Warn);
  EXPECT_EQ(s.message, "median 85.0 ms per set is over the budget of 20.0 ms; busy 100 % of the time: sets that "
                       "come more often than every 85 ms are dropped by the subscriber queue");
}

TEST(OdometryHealth, DroppedSetsAreCounted)
{
  OdometryHealth health(testParams());
  health.recordDropped(3);
  health.recordDropped(0);
  health.recordDropped(-2);  // not a count: ignored
  health.recordDropped(1);
  EXPECT_EQ(health.droppedTotal(), 4);
}

TEST(DiagnosticsParams, ValidateNamesTheParameter)
{
  EXPECT_EQ(DiagnosticsParams().validate(), "");
  DiagnosticsParams p;
  p.min_rate = 20.0;
  p.max_rate = 10.0;
  EXPECT_NE(p.validate().find("diagnostics/max_rate = 10: must be >= diagnostics/min_rate"), std::string::npos)
      << p.validate();
  p = DiagnosticsParams();
  p.window = 0;
  EXPECT_NE(p.validate().find("diagnostics/window"), std::string::npos) << p.validate();
  p = DiagnosticsParams();
  p.stale_after = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(p.validate().find("diagnostics/stale_after"), std::string::npos) << p.validate();
  p = DiagnosticsParams();
  p.period = 0.0;
  EXPECT_NE(p.validate().find("diagnostics/period"), std::string::npos) << p.validate();
}

}  // namespace
}  // namespace msd_vo

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
