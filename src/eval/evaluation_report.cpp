#include "msd_vo/eval/evaluation_report.h"

#include "msd_vo/eval/trajectory.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{
namespace
{
/// A minimal JSON writer: the package needs to emit one flat-ish object, which does not justify a
/// new dependency. It tracks commas and indentation; numbers use 12 significant digits.
class JsonWriter
{
public:
  void beginObject(const std::string& key = "")
  {
    open(key, '{');
  }
  void endObject()
  {
    close('}');
  }
  void beginArray(const std::string& key)
  {
    open(key, '[');
  }
  void endArray()
  {
    close(']');
  }
  void field(const std::string& key, const std::string& value)
  {
    prefix(key);
    out_ << quote(value);
  }
  void field(const std::string& key, const char* value)
  {
    field(key, std::string(value));
  }
  void field(const std::string& key, double value)
  {
    prefix(key);
    if (!std::isfinite(value))
    {
      out_ << "null";  // JSON has no NaN or infinity
      return;
    }
    char text[32];
    std::snprintf(text, sizeof(text), "%.12g", value);
    out_ << text;
  }
  void field(const std::string& key, std::size_t value)
  {
    prefix(key);
    out_ << value;
  }
  void field(const std::string& key, bool value)
  {
    prefix(key);
    out_ << (value ? "true" : "false");
  }
  std::string str() const
  {
    return out_.str() + "\n";
  }

private:
  static std::string quote(const std::string& text)
  {
    std::string quoted = "\"";
    for (const char c : text)
    {
      switch (c)
      {
        case '"':
          quoted += "\\\"";
          break;
        case '\\':
          quoted += "\\\\";
          break;
        case '\n':
          quoted += "\\n";
          break;
        case '\t':
          quoted += "\\t";
          break;
        case '\r':
          quoted += "\\r";
          break;
        default:
          if (static_cast<unsigned char>(c) < 0x20)
          {
            char escaped[8];
            std::snprintf(escaped, sizeof(escaped), "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
            quoted += escaped;
          }
          else
          {
            quoted += c;  // UTF-8 bytes pass through unchanged, which JSON allows
          }
      }
    }
    return quoted + "\"";
  }
  void prefix(const std::string& key)
  {
    if (!first_.empty())
    {
      out_ << (first_.back() ? "\n" : ",\n") << std::string(2 * first_.size(), ' ');
      first_.back() = false;
      if (!key.empty())
      {
        out_ << quote(key) << ": ";
      }
    }
  }
  void open(const std::string& key, char bracket)
  {
    prefix(key);
    out_ << bracket;
    first_.push_back(true);
  }
  void close(char bracket)
  {
    const bool empty = first_.back();
    first_.pop_back();
    if (!empty)
    {
      out_ << "\n" << std::string(2 * first_.size(), ' ');
    }
    out_ << bracket;
  }

  std::ostringstream out_;
  std::vector<bool> first_;  // per open bracket: nothing written inside yet
};

std::string fixed(double value, int decimals)
{
  if (!std::isfinite(value))
  {
    return "n/a";
  }
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

// Metres with centimetres, or with a tenth of a millimetre below 1 m (a robot standing still).
std::string metres(double value)
{
  return fixed(value, std::fabs(value) < 1.0 ? 4 : 2);
}

std::string ruleName(SegmentRule rule)
{
  return rule == SegmentRule::Absolute ? "absolute" : "short_sequence";
}

std::string describePairs(const RpeResult& rpe)
{
  std::ostringstream out;
  if (rpe.params.unit == DeltaUnit::Frames)
  {
    out << "delta " << rpe.params.delta << (rpe.params.delta == 1.0 ? " frame" : " frames");
  }
  else
  {
    out << "delta " << rpe.params.delta << " m of path on the "
        << (rpe.params.pairs_from_reference ? "ground truth" : "estimate (as evo)") << ", consecutive pairs";
  }
  return out.str();
}

// "  lateral  -0.186 +- 0.016 deg (sd 0.117; +: the ground truth heads further right)": the mean,
// its standard error and the spread of one component.
std::string directionLine(const char* name, const ErrorStatistics& stats, const char* positive)
{
  return std::string("  ") + name + fixed(stats.mean, 3) + " +- " + fixed(standardError(stats), 3) + " deg (sd " +
         fixed(stats.std_dev, 3) + "; +: the ground truth heads further " + positive + ")\n";
}

std::string formatTravelDirection(const EvaluationReport& report)
{
  const TravelDirectionOffset& direction = report.travel_direction;
  std::ostringstream out;
  out << "\nDirection of travel, ground truth minus estimate (" << direction.pairs << " frame pairs "
      << direction.pair_distance << " m apart on the ground truth)\n";
  if (direction.pairs == 0)
  {
    out << "  n/a: the ground truth moves too little for a pair\n";
    return out.str();
  }
  out << directionLine("lateral  ", direction.lateral, "right");
  out << directionLine("vertical ", direction.vertical, "down");
  out << "  (a constant offset is an angle between the camera and the frame the ground truth gives for it,\n"
         "   e.g. its GPS/INS-to-camera calibration; it adds to t_err in proportion to the length)\n";
  if (report.kitti_without_direction_offset)
  {
    const KittiMetricResult& turned = *report.kitti_without_direction_offset;
    const bool nominal = turned.rule == SegmentRule::ShortSequence;
    out << "  KITTI metric of the estimate turned by this mean offset: t_err "
        << fixed(turned.translation_error_percent, 3) << " %, r_err " << fixed(turned.rotation_error_deg_per_m, 5)
        << " deg/m";
    if (nominal)
      out << " (nominal " << fixed(turned.translation_error_percent_nominal, 3) << " %, "
          << fixed(turned.rotation_error_deg_per_m_nominal, 5) << " deg/m)";
    out << "\n  (what the offset costs; a diagnosis, not a result: the turn is measured on this ground truth)\n";
  }
  return out.str();
}

void writeStatistics(JsonWriter& json, const ErrorStatistics& stats, const std::string& unit)
{
  json.field("count", stats.count);
  json.field("rmse_" + unit, stats.rmse);
  json.field("mean_" + unit, stats.mean);
  json.field("median_" + unit, stats.median);
  json.field("std_" + unit, stats.std_dev);
  json.field("min_" + unit, stats.min);
  json.field("max_" + unit, stats.max);
}

void writeStatisticsObject(JsonWriter& json, const std::string& key, const ErrorStatistics& stats,
                           const std::string& unit)
{
  json.beginObject(key);
  writeStatistics(json, stats, unit);
  json.endObject();
}

// The four mean errors of a KITTI metric, by the distance covered and by the nominal length.
void writeKittiErrors(JsonWriter& json, const KittiMetricResult& kitti)
{
  json.field("translation_error_percent", kitti.translation_error_percent);
  json.field("rotation_error_deg_per_m", kitti.rotation_error_deg_per_m);
  json.field("translation_error_percent_nominal", kitti.translation_error_percent_nominal);
  json.field("rotation_error_deg_per_m_nominal", kitti.rotation_error_deg_per_m_nominal);
}

void writeRpe(JsonWriter& json, const std::string& key, const RpeResult& rpe)
{
  json.beginObject(key);
  json.field("delta", rpe.params.delta);
  json.field("delta_unit", rpe.params.unit == DeltaUnit::Frames ? "frames" : "m");
  json.field("pairs_from", rpe.params.pairs_from_reference ? "ground_truth" : "estimate");
  json.field("pairs", rpe.pairs.size());
  writeStatisticsObject(json, "translation", rpe.translation, "m");
  writeStatisticsObject(json, "rotation", rpe.rotation, "deg");
  json.endObject();
}
}  // namespace

EvaluationReport evaluateTrajectory(const std::vector<Eigen::Isometry3d>& ground_truth,
                                    const std::vector<Eigen::Isometry3d>& estimate, const EvaluationParams& params,
                                    const std::string& title)
{
  checkTrajectoryPair(ground_truth, estimate);
  EvaluationReport report = describeGroundTruth(ground_truth, title);
  report.has_estimate = true;
  report.estimate_path_length = trajectoryDistances(estimate).back();
  report.kitti = computeKittiMetric(ground_truth, estimate, params.kitti);
  report.ate = computeAte(ground_truth, estimate, params.ate);

  RpeParams per_frame;
  per_frame.delta = 1.0;
  per_frame.unit = DeltaUnit::Frames;
  report.rpe_per_frame = computeRpe(ground_truth, estimate, per_frame);

  RpeParams distance;
  distance.delta = params.rpe_distance;
  distance.unit = DeltaUnit::Meters;
  distance.pairs_from_reference = params.rpe_pairs_from_reference;
  report.rpe_distance = computeRpe(ground_truth, estimate, distance);
  report.travel_direction = computeTravelDirectionOffset(ground_truth, estimate);
  if (report.travel_direction.pairs > 0)
  {
    report.kitti_without_direction_offset = computeKittiMetric(
        ground_truth, withoutTravelDirectionOffset(estimate, report.travel_direction), params.kitti);
  }
  return report;
}

EvaluationReport describeGroundTruth(const std::vector<Eigen::Isometry3d>& ground_truth, const std::string& title)
{
  if (ground_truth.size() < 2)
  {
    throw std::runtime_error("need at least 2 poses to evaluate a trajectory, got " +
                             std::to_string(ground_truth.size()));
  }
  EvaluationReport report;
  report.title = title;
  report.frames = ground_truth.size();
  report.path_length = trajectoryDistances(ground_truth).back();
  return report;
}

std::string formatReportText(const EvaluationReport& report)
{
  std::ostringstream out;
  if (!report.title.empty())
  {
    out << report.title << "\n";
  }
  out << "frames               " << report.frames << "\n";
  out << "path length          " << metres(report.path_length) << " m (ground truth)";
  if (report.has_estimate)
  {
    out << ", " << metres(report.estimate_path_length) << " m (estimate)";
  }
  out << "\n";
  if (!report.has_estimate)
  {
    return out.str();
  }

  const KittiMetricResult& kitti = report.kitti;
  out << "\nKITTI devkit metric\n";
  out << "  rule               " << kitti.rule_description << "\n";
  out << "  t_err              " << fixed(kitti.translation_error_percent, 3) << " %\n";
  out << "  r_err              " << fixed(kitti.rotation_error_deg_per_m, 5) << " deg/m\n";
  if (kitti.rule == SegmentRule::ShortSequence)
  {
    out << "  t_err (nominal)    " << fixed(kitti.translation_error_percent_nominal, 3)
        << " %      (divided by the nominal length, as the devkit does)\n";
    out << "  r_err (nominal)    " << fixed(kitti.rotation_error_deg_per_m_nominal, 5) << " deg/m\n";
  }
  out << "  segments           " << kitti.segment_count << "\n";
  out << "  length [m]  segments  t_err [%]  r_err [deg/m]  covered [m]\n";
  for (const SegmentLengthSummary& row : kitti.per_length)
  {
    char line[160];
    std::snprintf(line, sizeof(line), "  %10s  %8zu  %9s  %13s  %11s\n", metres(row.length).c_str(), row.segment_count,
                  fixed(row.translation_error_percent, 3).c_str(), fixed(row.rotation_error_deg_per_m, 5).c_str(),
                  metres(row.mean_path_length).c_str());
    out << line;
  }
  if (report.kitti.rule == SegmentRule::ShortSequence)
    out << "  (a segment ends at the first frame covering its length; 'covered' is the mean ground-truth\n"
           "   distance of its segments, and on this short sequence the errors are divided by it)\n";
  else
    out << "  (as in the KITTI devkit, errors are divided by the nominal length; a segment ends at the\n"
           "   first frame covering it, 'covered' is the mean ground-truth distance of its segments)\n";

  const AteResult& ate = report.ate;
  out << "\nATE (alignment " << alignmentName(ate.alignment);
  if (ate.alignment == Alignment::Sim3)
  {
    out << ", scale " << fixed(ate.scale, 5);
  }
  out << ")\n";
  out << "  rmse " << fixed(ate.translation.rmse, 4) << " m   mean " << fixed(ate.translation.mean, 4)
      << " m   median " << fixed(ate.translation.median, 4) << " m   max " << fixed(ate.translation.max, 4) << " m\n";

  for (const RpeResult* rpe : { &report.rpe_per_frame, &report.rpe_distance })
  {
    out << "\nRPE (" << describePairs(*rpe) << ", " << rpe->pairs.size() << " pairs)\n";
    out << "  translation rmse " << fixed(rpe->translation.rmse, 4) << " m   mean " << fixed(rpe->translation.mean, 4)
        << " m   max " << fixed(rpe->translation.max, 4) << " m\n";
    out << "  rotation    rmse " << fixed(rpe->rotation.rmse, 4) << " deg   mean " << fixed(rpe->rotation.mean, 4)
        << " deg   max " << fixed(rpe->rotation.max, 4) << " deg\n";
  }
  out << formatTravelDirection(report);
  return out.str();
}

std::string formatReportJson(const EvaluationReport& report)
{
  JsonWriter json;
  json.beginObject();
  json.field("title", report.title);
  json.field("frames", report.frames);
  json.field("path_length_m", report.path_length);
  json.field("has_estimate", report.has_estimate);
  if (report.has_estimate)
  {
    json.field("estimate_path_length_m", report.estimate_path_length);

    const KittiMetricResult& kitti = report.kitti;
    json.beginObject("kitti");
    json.field("rule", ruleName(kitti.rule));
    json.field("rule_description", kitti.rule_description);
    json.field("segment_count", kitti.segment_count);
    writeKittiErrors(json, kitti);
    json.beginArray("per_length");
    for (const SegmentLengthSummary& row : kitti.per_length)
    {
      json.beginObject();
      json.field("length_m", row.length);
      json.field("segment_count", row.segment_count);
      json.field("translation_error_percent", row.translation_error_percent);
      json.field("rotation_error_deg_per_m", row.rotation_error_deg_per_m);
      json.field("mean_path_length_m", row.mean_path_length);
      json.endObject();
    }
    json.endArray();
    json.endObject();

    json.beginObject("ate");
    json.field("alignment", alignmentName(report.ate.alignment));
    json.field("scale", report.ate.scale);
    writeStatistics(json, report.ate.translation, "m");
    json.endObject();

    writeRpe(json, "rpe_per_frame", report.rpe_per_frame);
    writeRpe(json, "rpe_distance", report.rpe_distance);

    const TravelDirectionOffset& direction = report.travel_direction;
    json.beginObject("travel_direction");
    json.field("pair_distance_m", direction.pair_distance);
    json.field("pairs", direction.pairs);
    writeStatisticsObject(json, "lateral", direction.lateral, "deg");
    writeStatisticsObject(json, "vertical", direction.vertical, "deg");
    if (report.kitti_without_direction_offset)
    {
      json.beginObject("kitti_without_offset");
      writeKittiErrors(json, *report.kitti_without_direction_offset);
      json.endObject();
    }
    json.endObject();
  }
  json.endObject();
  return json.str();
}

}  // namespace msd_vo
