#include "msd_vo/eval/trajectory_error.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace msd_vo
{
namespace
{
constexpr double kRadToDeg = 180.0 / M_PI;
}  // namespace

std::string alignmentName(Alignment alignment)
{
  switch (alignment)
  {
    case Alignment::None:
      return "none";
    case Alignment::SE3:
      return "se3";
    case Alignment::Sim3:
      return "sim3";
  }
  return "unknown";
}

Alignment parseAlignment(const std::string& name)
{
  for (const Alignment alignment : { Alignment::None, Alignment::SE3, Alignment::Sim3 })
  {
    if (name == alignmentName(alignment))
    {
      return alignment;
    }
  }
  throw std::runtime_error("unknown alignment '" + name + "': use se3, sim3 or none");
}

ErrorStatistics computeStatistics(std::vector<double> values)
{
  ErrorStatistics stats;
  stats.count = values.size();
  if (values.empty())
  {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    stats.rmse = stats.mean = stats.median = stats.max = stats.min = stats.std_dev = nan;
    return stats;
  }
  const double n = static_cast<double>(values.size());
  double sum = 0.0;
  double sum_squares = 0.0;
  for (const double value : values)
  {
    sum += value;
    sum_squares += value * value;
  }
  stats.mean = sum / n;
  stats.rmse = std::sqrt(sum_squares / n);
  double sum_deviation = 0.0;
  for (const double value : values)
  {
    sum_deviation += (value - stats.mean) * (value - stats.mean);
  }
  stats.std_dev = std::sqrt(sum_deviation / n);

  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle), values.end());
  stats.median = values[middle];
  if (values.size() % 2 == 0)
  {
    // the lower middle value is the largest of the lower half, which nth_element left unsorted.
    const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle));
    stats.median = 0.5 * (lower + stats.median);
  }
  const auto extremes = std::minmax_element(values.begin(), values.end());
  stats.min = *extremes.first;
  stats.max = *extremes.second;
  return stats;
}

double standardError(const ErrorStatistics& stats)
{
  return stats.std_dev / std::sqrt(static_cast<double>(stats.count));
}

AteResult computeAte(const std::vector<Eigen::Isometry3d>& ground_truth,
                     const std::vector<Eigen::Isometry3d>& estimate, const AteParams& params)
{
  checkTrajectoryPair(ground_truth, estimate);
  const Eigen::Index n = static_cast<Eigen::Index>(ground_truth.size());
  Eigen::Matrix3Xd gt_positions(3, n);
  Eigen::Matrix3Xd est_positions(3, n);
  for (Eigen::Index i = 0; i < n; ++i)
  {
    gt_positions.col(i) = ground_truth[static_cast<std::size_t>(i)].translation();
    est_positions.col(i) = estimate[static_cast<std::size_t>(i)].translation();
  }

  AteResult result;
  result.alignment = params.alignment;
  if (params.alignment != Alignment::None)
  {
    const bool with_scale = params.alignment == Alignment::Sim3;
    if (with_scale)
    {
      const Eigen::Vector3d centre = est_positions.rowwise().mean();
      if ((est_positions.colwise() - centre).squaredNorm() <= 0.0)
      {
        throw std::runtime_error(
            "sim3 alignment impossible: all estimated positions are identical, so no scale can be found; "
            "use --align se3 or none");
      }
    }
    result.transform = Eigen::umeyama(est_positions, gt_positions, with_scale);
    result.scale = with_scale ? result.transform.block<3, 1>(0, 0).norm() : 1.0;
  }

  const Eigen::Matrix3d linear = result.transform.topLeftCorner<3, 3>();
  const Eigen::Vector3d offset = result.transform.topRightCorner<3, 1>();
  result.errors.resize(ground_truth.size());
  for (Eigen::Index i = 0; i < n; ++i)
  {
    const Eigen::Vector3d aligned = linear * est_positions.col(i) + offset;
    result.errors[static_cast<std::size_t>(i)] = (gt_positions.col(i) - aligned).norm();
  }
  result.translation = computeStatistics(result.errors);
  return result;
}

std::vector<std::pair<std::size_t, std::size_t>> relativePosePairs(const std::vector<Eigen::Isometry3d>& poses,
                                                                   double delta, DeltaUnit unit)
{
  if (!(delta > 0.0) || !std::isfinite(delta))
  {
    throw std::runtime_error("RPE delta must be positive and finite, got " + std::to_string(delta));
  }
  std::vector<std::size_t> ids;
  if (unit == DeltaUnit::Frames)
  {
    if (delta != std::floor(delta))
    {
      throw std::runtime_error("RPE delta in frames must be a whole number, got " + std::to_string(delta));
    }
    const std::size_t step = static_cast<std::size_t>(delta);
    for (std::size_t i = 0; i < poses.size(); i += step)
    {
      ids.push_back(i);
    }
  }
  else
  {
    // evo (filter_pairs_by_path, consecutive pairs) restarts the accumulation at each recorded
    // index and never records frame 0 itself; kept identical so the numbers compare.
    double accumulated = 0.0;
    for (std::size_t i = 1; i < poses.size(); ++i)
    {
      accumulated += (poses[i].translation() - poses[i - 1].translation()).norm();
      if (accumulated >= delta)
      {
        ids.push_back(i);
        accumulated = 0.0;
      }
    }
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t k = 1; k < ids.size(); ++k)
  {
    pairs.emplace_back(ids[k - 1], ids[k]);
  }
  return pairs;
}

RpeResult computeRpe(const std::vector<Eigen::Isometry3d>& ground_truth,
                     const std::vector<Eigen::Isometry3d>& estimate, const RpeParams& params)
{
  checkTrajectoryPair(ground_truth, estimate);
  RpeResult result;
  result.params = params;
  result.pairs = relativePosePairs(params.pairs_from_reference ? ground_truth : estimate, params.delta, params.unit);

  std::vector<double> translation_errors;
  std::vector<double> rotation_errors;
  translation_errors.reserve(result.pairs.size());
  rotation_errors.reserve(result.pairs.size());
  for (const auto& pair : result.pairs)
  {
    const Eigen::Isometry3d gt_motion = relativePose(ground_truth[pair.first], ground_truth[pair.second]);
    const Eigen::Isometry3d est_motion = relativePose(estimate[pair.first], estimate[pair.second]);
    const Eigen::Isometry3d error = relativePose(gt_motion, est_motion);
    translation_errors.push_back(error.translation().norm());
    rotation_errors.push_back(kRadToDeg * rotationAngle(error.linear()));
  }
  result.translation = computeStatistics(translation_errors);
  result.rotation = computeStatistics(rotation_errors);
  return result;
}

TravelDirectionOffset computeTravelDirectionOffset(const std::vector<Eigen::Isometry3d>& ground_truth,
                                                   const std::vector<Eigen::Isometry3d>& estimate,
                                                   double pair_distance)
{
  checkTrajectoryPair(ground_truth, estimate);
  TravelDirectionOffset result;
  result.pair_distance = pair_distance;
  const auto azimuth = [](const Eigen::Vector3d& t) { return std::atan2(t.x(), t.z()); };
  const auto elevation = [](const Eigen::Vector3d& t) { return std::atan2(t.y(), std::hypot(t.x(), t.z())); };
  std::vector<double> lateral;
  std::vector<double> vertical;
  for (const auto& pair : relativePosePairs(ground_truth, pair_distance, DeltaUnit::Meters))
  {
    const Eigen::Vector3d gt = relativePose(ground_truth[pair.first], ground_truth[pair.second]).translation();
    const Eigen::Vector3d est = relativePose(estimate[pair.first], estimate[pair.second]).translation();
    if (!(est.norm() > 0.0))
      continue;  // an estimate that stands still has no direction to compare
    // remainder() wraps to [-pi, pi]: a drive straight backwards gives azimuths near +-pi
    lateral.push_back(kRadToDeg * std::remainder(azimuth(gt) - azimuth(est), 2.0 * M_PI));
    vertical.push_back(kRadToDeg * (elevation(gt) - elevation(est)));
  }
  result.pairs = lateral.size();
  result.lateral = computeStatistics(lateral);
  result.vertical = computeStatistics(vertical);
  return result;
}

std::vector<Eigen::Isometry3d> withoutTravelDirectionOffset(const std::vector<Eigen::Isometry3d>& estimate,
                                                            const TravelDirectionOffset& offset)
{
  if (offset.pairs == 0 || !std::isfinite(offset.lateral.mean) || !std::isfinite(offset.vertical.mean))
    throw std::runtime_error("no travel direction offset to take out: it was measured on no frame pair");
  // The ground truth heads further right (+x) by a turn about +y, further down (+y) by one about -x.
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(offset.lateral.mean / kRadToDeg, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(-offset.vertical.mean / kRadToDeg, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  std::vector<Eigen::Isometry3d> turned = estimate;
  for (Eigen::Isometry3d& pose : turned)
    pose.linear() = pose.linear() * turn.transpose();
  return turned;
}

}  // namespace msd_vo
