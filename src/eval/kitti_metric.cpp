#include "msd_vo/eval/kitti_metric.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{
namespace
{
constexpr double kRadToDeg = 180.0 / M_PI;

// Whole numbers without decimals (100, 20 %), others with two (12.77 m), below 1 with 3 digits.
std::string formatLengths(const std::vector<double>& lengths)
{
  std::string out;
  for (std::size_t i = 0; i < lengths.size(); ++i)
  {
    char text[64];
    const bool whole = std::fabs(lengths[i] - std::round(lengths[i])) < 1e-9;
    std::snprintf(text, sizeof(text), whole ? "%.0f" : std::fabs(lengths[i]) < 1.0 ? "%.3g" : "%.2f", lengths[i]);
    out += (i == 0 ? "" : ", ") + std::string(text);
  }
  return out;
}
}  // namespace

KittiMetricResult computeKittiMetric(const std::vector<Eigen::Isometry3d>& ground_truth,
                                     const std::vector<Eigen::Isometry3d>& estimate, const KittiMetricParams& params)
{
  checkTrajectoryPair(ground_truth, estimate);
  if (params.step == 0)
  {
    throw std::runtime_error("KITTI metric: step must be at least 1 frame");
  }
  if (params.segment_lengths.empty() || params.short_sequence_fractions.empty())
  {
    throw std::runtime_error("KITTI metric: segment_lengths and short_sequence_fractions must not be empty");
  }
  for (const double length : params.segment_lengths)
  {
    if (!(length > 0.0))
    {
      throw std::runtime_error("KITTI metric: segment lengths must be positive, got " + std::to_string(length));
    }
  }
  for (const double fraction : params.short_sequence_fractions)
  {
    if (!(fraction > 0.0 && fraction <= 1.0))
    {
      throw std::runtime_error("KITTI metric: short-sequence fractions must be in (0, 1], got " +
                               std::to_string(fraction));
    }
  }

  KittiMetricResult result;
  const std::vector<double> distances = trajectoryDistances(ground_truth);
  result.path_length = distances.back();

  const double shortest = *std::min_element(params.segment_lengths.begin(), params.segment_lengths.end());
  std::vector<double> lengths;
  std::ostringstream rule;
  if (result.path_length >= shortest)
  {
    result.rule = SegmentRule::Absolute;
    lengths = params.segment_lengths;
    rule << "segments of " << formatLengths(lengths) << " m";
  }
  else
  {
    result.rule = SegmentRule::ShortSequence;
    std::vector<double> percent;
    for (const double fraction : params.short_sequence_fractions)
    {
      lengths.push_back(fraction * result.path_length);
      percent.push_back(100.0 * fraction);
    }
    rule << "short sequence (path " << formatLengths({ result.path_length }) << " m < " << formatLengths({ shortest })
         << " m): segments of " << formatLengths(percent) << " % of the path = " << formatLengths(lengths)
         << " m, errors per metre covered";
  }
  rule << ", first frame every " << params.step << (params.step == 1 ? " frame" : " frames");
  result.rule_description = rule.str();

  result.per_length.resize(lengths.size());
  for (std::size_t k = 0; k < lengths.size(); ++k)
  {
    result.per_length[k].length = lengths[k];
  }
  // A path of zero length (standing still) has segments of zero length: no drift per metre exists.
  const bool usable = result.path_length > 0.0;

  std::vector<double> sum_translation(lengths.size(), 0.0);
  std::vector<double> sum_rotation(lengths.size(), 0.0);
  std::vector<double> sum_path(lengths.size(), 0.0);
  double total_translation_nominal = 0.0;  // metres of error per nominal metre, summed
  double total_rotation_nominal = 0.0;
  for (std::size_t first = 0; usable && first < ground_truth.size(); first += params.step)
  {
    for (std::size_t k = 0; k < lengths.size(); ++k)
    {
      const double target = distances[first] + lengths[k];
      // distances never decrease, so the first index reaching the target is a lower bound.
      const auto it = std::lower_bound(distances.begin() + static_cast<std::ptrdiff_t>(first), distances.end(), target);
      if (it == distances.end())
      {
        continue;
      }
      const std::size_t last = static_cast<std::size_t>(it - distances.begin());
      const Eigen::Isometry3d gt_motion = relativePose(ground_truth[first], ground_truth[last]);
      const Eigen::Isometry3d est_motion = relativePose(estimate[first], estimate[last]);
      const Eigen::Isometry3d error = relativePose(gt_motion, est_motion);

      SegmentError segment;
      segment.first_frame = first;
      segment.last_frame = last;
      segment.length = lengths[k];
      segment.path_length = distances[last] - distances[first];
      // The devkit divides by the nominal length. On a short sequence a segment is only a few
      // frame spacings long and the first frame reaching the length overshoots it by up to one
      // spacing (5 % on 13 m at 10 Hz), so there the divisor is the distance actually covered:
      // a trajectory scaled by 1 % then scores 1 %.
      const double divisor = result.rule == SegmentRule::ShortSequence ? segment.path_length : lengths[k];
      const double translation_error = error.translation().norm();  // [m]
      const double rotation_error = rotationAngle(error.linear());  // [rad]
      segment.translation_error = translation_error / divisor;
      segment.rotation_error = rotation_error / divisor;
      result.segments.push_back(segment);
      sum_translation[k] += segment.translation_error;
      sum_rotation[k] += segment.rotation_error;
      sum_path[k] += segment.path_length;
      total_translation_nominal += translation_error / lengths[k];
      total_rotation_nominal += rotation_error / lengths[k];
      ++result.per_length[k].segment_count;
    }
  }

  const double nan = std::numeric_limits<double>::quiet_NaN();
  double total_translation = 0.0;
  double total_rotation = 0.0;
  for (std::size_t k = 0; k < lengths.size(); ++k)
  {
    SegmentLengthSummary& summary = result.per_length[k];
    const double count = static_cast<double>(summary.segment_count);
    summary.translation_error_percent = summary.segment_count > 0 ? 100.0 * sum_translation[k] / count : nan;
    summary.rotation_error_deg_per_m = summary.segment_count > 0 ? kRadToDeg * sum_rotation[k] / count : nan;
    summary.mean_path_length = summary.segment_count > 0 ? sum_path[k] / count : nan;
    total_translation += sum_translation[k];
    total_rotation += sum_rotation[k];
    result.segment_count += summary.segment_count;
  }
  const double count = static_cast<double>(result.segment_count);
  result.translation_error_percent = result.segment_count > 0 ? 100.0 * total_translation / count : nan;
  result.rotation_error_deg_per_m = result.segment_count > 0 ? kRadToDeg * total_rotation / count : nan;
  result.translation_error_percent_nominal =
      result.segment_count > 0 ? 100.0 * total_translation_nominal / count : nan;
  result.rotation_error_deg_per_m_nominal = result.segment_count > 0 ? kRadToDeg * total_rotation_nominal / count : nan;
  return result;
}

}  // namespace msd_vo
