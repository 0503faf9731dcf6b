#include "msd_vo/ros/odometry_health.h"

#include "msd_vo/core/parameter_check.h"

#include <algorithm>
#include <cstdio>
#include <iterator>
#include <vector>

namespace msd_vo
{

namespace
{

std::string format(const char* pattern, double a, double b = 0.0)
{
  char text[160];
  std::snprintf(text, sizeof(text), pattern, a, b);
  return text;
}

}  // namespace

std::string DiagnosticsParams::validate() const
{
  ParameterCheck check;
  check.inRangeAbove("diagnostics/period", period, 0.0, 60.0)
      .inRangeAbove("diagnostics/min_rate", min_rate, 0.0, 1000.0)
      .inRange("diagnostics/max_rate", max_rate, 0.0, 1000.0)
      .rule(!(max_rate < min_rate), "diagnostics/max_rate", max_rate, "must be >= diagnostics/min_rate")
      .inRangeAbove("diagnostics/time_budget_ms", time_budget_ms, 0.0, 1e4)
      .inRange("diagnostics/window", window, 1, 10000)
      .inRangeAbove("diagnostics/error_after", error_after, 0.0, 3600.0)
      .inRangeAbove("diagnostics/stale_after", stale_after, 0.0, 3600.0);
  return check.message();
}

OdometryHealth::OdometryHealth(const DiagnosticsParams& params) : params_(params)
{
}

void OdometryHealth::recordProcessed(double now, bool lost, const std::string& reason, double processing_ms,
                                     double disparity_offset_px, double right_scale_px)
{
  has_input_ = true;
  last_input_ = now;
  rejecting_ = false;
  window_.push_back(Sample{ lost, processing_ms, now });
  while (window_.size() > static_cast<std::size_t>(params_.window))
    window_.pop_front();
  ++processed_total_;
  if (lost)
  {
    ++lost_total_;
    last_loss_ = reason;
  }
  disparity_offset_px_ = disparity_offset_px;
  right_scale_px_ = right_scale_px;
}

void OdometryHealth::recordRejected(double now, const std::string& reason)
{
  if (!rejecting_)
    rejecting_since_ = now;
  rejecting_ = true;
  has_input_ = true;
  last_input_ = now;
  ++rejected_total_;
  last_rejection_ = reason;
}

void OdometryHealth::recordDropped(int sets)
{
  dropped_total_ += std::max(0, sets);
}

HealthStatus OdometryHealth::tracking(double now) const
{
  if (!has_input_)
    return { HealthLevel::Stale, "no stereo set received yet" };
  const double silent = now - last_input_;
  if (silent > params_.stale_after)
    return { HealthLevel::Stale, format("no stereo set for %.1f s", silent) };
  if (rejecting_)
  {
    const double since = now - rejecting_since_;
    const HealthLevel level = since >= params_.error_after ? HealthLevel::Error : HealthLevel::Warn;
    return { level, format("every stereo set rejected for %.1f s: ", since) + last_rejection_ };
  }
  const int lost = lostInWindow();
  if (lost > 0)
  {
    return { HealthLevel::Warn, format("%.0f of the last %.0f frames lost", lost, framesInWindow()) +
                                    (last_loss_.empty() ? std::string() : " (last: " + last_loss_ + ")") };
  }
  return { HealthLevel::Ok, "tracking" };
}

HealthStatus OdometryHealth::processingTime() const
{
  if (window_.empty())
    return { HealthLevel::Ok, "no frame processed yet" };
  const double median = medianProcessingMs();
  const double busy = busyShare();
  const std::string capacity =
      busy >= kBusyShareWarn ?
          format("; busy %.0f %% of the time: sets that come more often than every %.0f ms are dropped by the "
                 "subscriber queue",
                 100.0 * busy, median) :
          std::string();
  if (median > params_.time_budget_ms)
    return { HealthLevel::Warn, format("median %.1f ms per set is over the budget of %.1f ms", median,
                                       params_.time_budget_ms) +
                                    capacity };
  const std::string summary = format("median %.1f ms per set, max %.1f ms", median, maxProcessingMs());
  return { capacity.empty() ? HealthLevel::Ok : HealthLevel::Warn, summary + capacity };
}

double OdometryHealth::busyShare() const
{
  if (window_.size() < 2)
    return 0.0;
  const double elapsed = window_.back().time - window_.front().time;
  double busy_ms = 0.0;
  for (auto sample = std::next(window_.begin()); sample != window_.end(); ++sample)
    busy_ms += sample->processing_ms;
  return elapsed > 0.0 ? busy_ms / (1000.0 * elapsed) : 0.0;
}

double OdometryHealth::medianProcessingMs() const
{
  if (window_.empty())
    return 0.0;
  std::vector<double> times;
  times.reserve(window_.size());
  for (const Sample& sample : window_)
    times.push_back(sample.processing_ms);
  const std::size_t middle = times.size() / 2;
  std::nth_element(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(middle), times.end());
  double median = times[middle];
  if (times.size() % 2 == 0)
    median = 0.5 * (median + *std::max_element(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(middle)));
  return median;
}

double OdometryHealth::maxProcessingMs() const
{
  double most = 0.0;
  for (const Sample& sample : window_)
    most = std::max(most, sample.processing_ms);
  return most;
}

int OdometryHealth::lostInWindow() const
{
  return static_cast<int>(std::count_if(window_.begin(), window_.end(), [](const Sample& s) { return s.lost; }));
}

int OdometryHealth::framesInWindow() const
{
  return static_cast<int>(window_.size());
}

}  // namespace msd_vo
