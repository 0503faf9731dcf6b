#ifndef MSD_VO_ROS_ODOMETRY_HEALTH_H
#define MSD_VO_ROS_ODOMETRY_HEALTH_H

#include <deque>
#include <string>

namespace msd_vo
{

/// @brief Bounds of the node's health report on /diagnostics (private namespace, ~diagnostics/...).
struct DiagnosticsParams
{
  double period = 1.0;           ///< between two reports on /diagnostics (wall time) [s], (0, 60]
  double min_rate = 5.0;         ///< lowest expected rate of synchronised stereo sets [Hz], (0, max_rate]
  double max_rate = 60.0;        ///< highest expected rate [Hz], >= min_rate, <= 1000
  double time_budget_ms = 50.0;  ///< median processing time per set above which the node warns [ms], (0, 1e4]
  int window = 50;               ///< frames over which time and lost frames are counted, 1..10000
  double error_after = 3.0;      ///< rejected input (calibration, images) for this long is an error [s], (0, 3600]
  double stale_after = 2.0;      ///< no stereo set for this long is stale [s], (0, 3600]

  /// @return empty when consistent, otherwise the parameter (as diagnostics/NAME) and what to change.
  std::string validate() const;
};

/// @brief Levels as in diagnostic_msgs/DiagnosticStatus (OK 0, WARN 1, ERROR 2, STALE 3).
enum class HealthLevel
{
  Ok = 0,
  Warn = 1,
  Error = 2,
  Stale = 3,
};

/// @brief One line of the report: a level and the message that goes with it.
struct HealthStatus
{
  HealthLevel level = HealthLevel::Stale;
  std::string message;
};

/**
 * @brief The node's health, from the events of its stereo callback: what /diagnostics reports.
 *
 * Plain C++ (no ROS types) so that the rules can be tested without a master. Times are seconds
 * of a monotonic clock chosen by the caller (the wrapper uses wall time: a robot whose camera
 * stops must go stale even when /clock stops too).
 *
 * Tracking state, checked in this order:
 *   - STALE: no stereo set yet, or none for DiagnosticsParams::stale_after;
 *   - ERROR: every set since DiagnosticsParams::error_after or longer was rejected (invalid
 *     calibration, wrong encoding, size mismatch, ...): the message gives the last reason;
 *   - WARN: the last sets were rejected (for a shorter time), or frames were lost (tracking
 *     failed) among the last DiagnosticsParams::window processed frames;
 *   - OK otherwise.
 * Processing time: median and maximum over the last window frames; WARN when the median is over
 * DiagnosticsParams::time_budget_ms, or when the node was busy processing for kBusyShareWarn or
 * more of the wall time between the window's first and last set (then the subscriber queues drop
 * the sets that come faster, which no callback sees: the rate reported is the processed one).
 *
 * Not thread-safe: the wrapper calls it under its own mutex.
 */
class OdometryHealth
{
public:
  explicit OdometryHealth(const DiagnosticsParams& params = DiagnosticsParams());

  /// @brief A set that reached the core and was processed; @p lost: tracking failed on it.
  /// @param processing_ms core and wrapper time of the set [ms]
  /// @param reason why it was lost (empty when not lost)
  /// @param disparity_offset_px, right_scale_px the stereo corrections learnt so far (FrameResult),
  ///        shown by the tracking status
  void recordProcessed(double now, bool lost, const std::string& reason, double processing_ms,
                       double disparity_offset_px, double right_scale_px);
  /// @brief A set rejected before or by the core (calibration, images, stamp), with the reason.
  void recordRejected(double now, const std::string& reason);
  /// @brief Sets that the synchroniser dropped (incomplete: a topic's message never came).
  void recordDropped(int sets);

  HealthStatus tracking(double now) const;
  HealthStatus processingTime() const;

  /// Share of the wall time spent processing at which processingTime() warns: the node is at capacity.
  static constexpr double kBusyShareWarn = 0.9;

  double medianProcessingMs() const;  ///< 0 without frames
  double maxProcessingMs() const;     ///< 0 without frames
  int lostInWindow() const;           ///< lost frames among the last window processed frames
  int framesInWindow() const;         ///< processed frames in the window (<= window)
  /// Processing time of the window's sets after its first over the wall time from its first to its
  /// last set [0, 1+]; 0 with fewer than two sets.
  double busyShare() const;
  long processedTotal() const { return processed_total_; }
  long lostTotal() const { return lost_total_; }
  long rejectedTotal() const { return rejected_total_; }
  long droppedTotal() const { return dropped_total_; }
  double disparityOffsetPx() const { return disparity_offset_px_; }
  double rightScalePx() const { return right_scale_px_; }
  const std::string& lastRejection() const { return last_rejection_; }
  const std::string& lastLoss() const { return last_loss_; }

private:
  struct Sample
  {
    bool lost;
    double processing_ms;
    double time;  // wall clock when it was recorded [s]
  };

  DiagnosticsParams params_;
  std::deque<Sample> window_;
  bool has_input_ = false;
  double last_input_ = 0.0;
  bool rejecting_ = false;         // the last set was rejected
  double rejecting_since_ = 0.0;   // first rejection of the current run of rejected sets
  long processed_total_ = 0;
  long lost_total_ = 0;
  long rejected_total_ = 0;
  long dropped_total_ = 0;
  double disparity_offset_px_ = 0.0;
  double right_scale_px_ = 0.0;
  std::string last_rejection_;
  std::string last_loss_;
};

}  // namespace msd_vo

#endif  // MSD_VO_ROS_ODOMETRY_HEALTH_H
