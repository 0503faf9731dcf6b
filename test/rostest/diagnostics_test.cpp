// The node's report on /diagnostics (issue 13), driven through each tracking state by a feeder
// that publishes stereo sets at 10 Hz: no input yet (STALE), good frames (OK, and the set rate
// and processing time tasks OK), black frames (WARN: frames lost), a zero baseline in camera_info
// (WARN, then ERROR after ~diagnostics/error_after), the input stopped (STALE), and good frames
// again (OK). Each state is awaited with a deadline; the message of the last report is printed
// when it does not come.
//
// Private parameters (set in the .test file):
//   ~node (string, "/stereo_odometry")   the odometry: its diagnostics are "NAME: tracking", ...
//   ~stereo (string, "/stereo")          namespace of the camera topics
// The node's ~diagnostics/... parameters are read from its private namespace.

#include "rostest_support.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace
{

using msd_vo::test::StereoPublishers;
using msd_vo::test::SyntheticFrames;
using msd_vo::test::toImage;
using msd_vo::test::waitFor;
using Status = diagnostic_msgs::DiagnosticStatus;

constexpr int kWidth = 480;
constexpr int kHeight = 200;
constexpr int kFrames = 48;
constexpr double kFramePeriod = 0.1;  // [s] 10 Hz, as the synthetic drive

SyntheticFrames& sequence()
{
  static SyntheticFrames s(kWidth, kHeight, kFrames);
  return s;
}

enum class Feed
{
  Stopped,
  Good,
  Black,
  ZeroBaseline,
};

/// Publishes one stereo set every 0.1 s (wall time) of the kind set by feed(), on its own thread.
class Feeder
{
public:
  explicit Feeder(const std::string& stereo)
  {
    ros::NodeHandle nh;
    publishers_.advertise(nh, stereo, 10);
    thread_ = std::thread([this] { run(); });
  }

  ~Feeder()
  {
    done_ = true;
    thread_.join();
  }

  bool connected() const
  {
    return publishers_.connected();
  }

  void feed(Feed kind)
  {
    kind_ = kind;
  }

private:
  void run()
  {
    const SyntheticFrames& seq = sequence();
    const msd_vo::StereoCamera& c = seq.options.camera;
    const cv::Mat black = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
    ros::Time stamp = ros::Time::now();
    int step = 0;
    auto next = std::chrono::steady_clock::now();
    while (!done_ && ros::ok())
    {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(kFramePeriod));
      std::this_thread::sleep_until(next);
      const Feed kind = kind_;
      if (kind == Feed::Stopped)
        continue;
      // forward through the sequence, then backwards: no jump in the motion
      const int period = 2 * (kFrames - 1);
      const int phase = step++ % period;
      const std::size_t index = static_cast<std::size_t>(phase < kFrames ? phase : period - phase);
      stamp += ros::Duration(kFramePeriod);
      const cv::Mat& l = kind == Feed::Black ? black : seq.left[index];
      const cv::Mat& r = kind == Feed::Black ? black : seq.right[index];
      publishers_.left.publish(toImage(l, sensor_msgs::image_encodings::MONO8, stamp, "camera_left_optical"));
      publishers_.right.publish(toImage(r, sensor_msgs::image_encodings::MONO8, stamp, "camera_right_optical"));
      publishers_.publishInfo(c, kWidth, kHeight, kind == Feed::ZeroBaseline ? 0.0 : c.baseline, stamp);
    }
  }

  StereoPublishers publishers_;
  std::atomic<Feed> kind_{ Feed::Stopped };
  std::atomic<bool> done_{ false };
  std::thread thread_;
};

/// Every status of the node on /diagnostics, in order of arrival.
class DiagnosticsRecorder
{
public:
  explicit DiagnosticsRecorder(const std::string& node) : prefix_(node.substr(1) + ": ")
  {
    ros::NodeHandle nh;
    sub_ = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
        "/diagnostics", 100, [this](const diagnostic_msgs::DiagnosticArrayConstPtr& msg) {
          std::lock_guard<std::mutex> lock(mutex_);
          for (const Status& status : msg->status)
            statuses_.push_back(status);
        });
  }

  std::size_t count()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return statuses_.size();
  }

  /// Waits for a status "NODE: @p task" of @p level whose message contains @p text, among those
  /// that arrived after the first @p since; @p last gets the last status of that task seen.
  bool waitFor(const std::string& task, unsigned char level, const std::string& text, std::size_t since,
               double seconds, Status& last)
  {
    return msd_vo::test::waitFor(
        [&] {
          std::lock_guard<std::mutex> lock(mutex_);
          for (std::size_t i = since; i < statuses_.size(); ++i)
          {
            const Status& s = statuses_[i];
            if (s.name != prefix_ + task)
              continue;
            last = s;
            if (s.level == level && s.message.find(text) != std::string::npos)
              return true;
          }
          return false;
        },
        seconds);
  }

  /// The levels of "NODE: @p task" that arrived after the first @p since, in order.
  std::vector<int> levels(const std::string& task, std::size_t since)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<int> out;
    for (std::size_t i = since; i < statuses_.size(); ++i)
    {
      if (statuses_[i].name == prefix_ + task)
        out.push_back(statuses_[i].level);
    }
    return out;
  }

private:
  std::string prefix_;
  std::mutex mutex_;
  std::vector<Status> statuses_;
  ros::Subscriber sub_;
};

std::string describe(const Status& s)
{
  std::string text = "'" + s.name + "' level " + std::to_string(static_cast<int>(s.level)) + ": '" + s.message + "'";
  for (const diagnostic_msgs::KeyValue& kv : s.values)
    text += "\n    " + kv.key + ": " + kv.value;
  return text;
}

class DiagnosticsTest : public testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    ros::NodeHandle pnh("~");
    pnh.param<std::string>("node", node_, "/stereo_odometry");
    pnh.param<std::string>("stereo", stereo_, "/stereo");
    ros::param::param(node_ + "/diagnostics/error_after", error_after_, 3.0);
    ros::param::param(node_ + "/diagnostics/stale_after", stale_after_, 2.0);
    ros::param::param(node_ + "/diagnostics/period", period_, 1.0);
    sequence();  // render before any deadline starts
    recorder_ = std::make_unique<DiagnosticsRecorder>(node_);
    feeder_ = std::make_unique<Feeder>(stereo_);
  }

  static void TearDownTestSuite()
  {
    feeder_.reset();
    recorder_.reset();
  }

  /// Deadline for a state: the node's own delays, five reports, and slack for a loaded machine.
  static double deadline(double delay = 0.0)
  {
    return delay + 5.0 * period_ + 20.0;
  }

  static std::string node_;
  static std::string stereo_;
  static double error_after_;
  static double stale_after_;
  static double period_;
  static std::unique_ptr<DiagnosticsRecorder> recorder_;
  static std::unique_ptr<Feeder> feeder_;
};

std::string DiagnosticsTest::node_;
std::string DiagnosticsTest::stereo_;
double DiagnosticsTest::error_after_ = 3.0;
double DiagnosticsTest::stale_after_ = 2.0;
double DiagnosticsTest::period_ = 1.0;
std::unique_ptr<DiagnosticsRecorder> DiagnosticsTest::recorder_;
std::unique_ptr<Feeder> DiagnosticsTest::feeder_;

// The tests run in this order (gtest's default) and share the node: each drives the next state.

TEST_F(DiagnosticsTest, StaleBeforeAnySet)
{
  Status last;
  EXPECT_TRUE(recorder_->waitFor("tracking", Status::STALE, "no stereo set received yet", 0, deadline(), last))
      << "last: " << describe(last);
  ASSERT_TRUE(waitFor([] { return feeder_->connected(); }, 60.0)) << "the odometry did not subscribe to " << stereo_;
}

TEST_F(DiagnosticsTest, GoodFramesAreOk)
{
  const std::size_t since = recorder_->count();
  feeder_->feed(Feed::Good);
  Status last;
  EXPECT_TRUE(recorder_->waitFor("tracking", Status::OK, "tracking", since, deadline(), last))
      << "last: " << describe(last);
  // The stereo corrections learnt so far are among its values.
  for (const char* key : { "disparity offset [px]", "right-image scale [px]" })
    EXPECT_TRUE(std::any_of(last.values.begin(), last.values.end(),
                            [&](const diagnostic_msgs::KeyValue& kv) { return kv.key == key; }))
        << key << " missing in " << describe(last);
  EXPECT_TRUE(recorder_->waitFor("processing time", Status::OK, "median", since, deadline(), last))
      << "last: " << describe(last);
  // FrequencyStatus: the rate over its window of 5 reports, 10 Hz against [min_rate, max_rate]
  EXPECT_TRUE(recorder_->waitFor("stereo set rate", Status::OK, "Desired frequency met", since, deadline(), last))
      << "last: " << describe(last);
}

TEST_F(DiagnosticsTest, BlackFramesWarnThatFramesWereLost)
{
  std::size_t since = recorder_->count();
  feeder_->feed(Feed::Black);
  Status last;
  EXPECT_TRUE(recorder_->waitFor("tracking", Status::WARN, "frames lost", since, deadline(), last))
      << "last: " << describe(last);
  // back to OK once the lost frames have left the window
  since = recorder_->count();
  feeder_->feed(Feed::Good);
  EXPECT_TRUE(recorder_->waitFor("tracking", Status::OK, "tracking", since, deadline(), last))
      << "last: " << describe(last);
}

TEST_F(DiagnosticsTest, ZeroBaselineWarnsThenIsAnError)
{
  const std::size_t since = recorder_->count();
  feeder_->feed(Feed::ZeroBaseline);
  Status last;
  EXPECT_TRUE(recorder_->waitFor("tracking", Status::ERROR, "baseline", since, deadline(error_after_), last))
      << "last: " << describe(last);
  EXPECT_NE(last.message.find("every stereo set rejected for"), std::string::npos) << describe(last);
  // Before the error: at least one WARN (rejected for less than error_after), no ERROR.
  const std::vector<int> levels = recorder_->levels("tracking", since);
  std::size_t first_error = 0;
  while (first_error < levels.size() && levels[first_error] != Status::ERROR)
    ++first_error;
  bool warned = false;
  for (std::size_t i = 0; i < first_error; ++i)
    warned = warned || levels[i] == Status::WARN;
  EXPECT_TRUE(warned) << "no WARN report before the first ERROR (error_after " << error_after_ << " s, period "
                      << period_ << " s)";
}

TEST_F(DiagnosticsTest, StoppedInputIsStale)
{
  std::size_t since = recorder_->count();
  feeder_->feed(Feed::Stopped);
  Status last;
  EXPECT_TRUE(recorder_->waitFor("tracking", Status::STALE, "no stereo set for", since, deadline(stale_after_), last))
      << "last: " << describe(last);
  // and the rate task has no events
  EXPECT_TRUE(recorder_->waitFor("stereo set rate", Status::ERROR, "No events", since, deadline(), last))
      << "last: " << describe(last);

  // the camera comes back: OK again
  since = recorder_->count();
  feeder_->feed(Feed::Good);
  EXPECT_TRUE(recorder_->waitFor("tracking", Status::OK, "tracking", since, deadline(), last))
      << "last: " << describe(last);
}

}  // namespace

int main(int argc, char** argv)
{
  return msd_vo::test::runTestsWithSpinner(argc, argv, "diagnostics_test");
}
