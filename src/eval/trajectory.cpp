#include "msd_vo/eval/trajectory.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace msd_vo
{

std::vector<double> trajectoryDistances(const std::vector<Eigen::Isometry3d>& poses)
{
  std::vector<double> distances(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i)
  {
    distances[i] = distances[i - 1] + (poses[i].translation() - poses[i - 1].translation()).norm();
  }
  return distances;
}

double rotationAngle(const Eigen::Matrix3d& rotation)
{
  const double cos_angle = 0.5 * (rotation.trace() - 1.0);
  // vee(R - R^T) = 2 sin(angle) axis; it is exactly zero for R = A^T A computed in floating point,
  // because that product is exactly symmetric.
  const Eigen::Vector3d twice_sin_axis(rotation(2, 1) - rotation(1, 2), rotation(0, 2) - rotation(2, 0),
                                       rotation(1, 0) - rotation(0, 1));
  return std::atan2(0.5 * twice_sin_axis.norm(), cos_angle);
}

Eigen::Isometry3d relativePose(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to)
{
  // Entry (i, j) of R_from^T R_to as the dot product of columns i and j: for from == to this is
  // symmetric bit for bit, which Eigen's 3x3 product kernels do not promise (they reorder sums).
  const Eigen::Matrix3d from_rotation = from.linear();
  const Eigen::Matrix3d to_rotation = to.linear();
  const Eigen::Vector3d offset = to.translation() - from.translation();
  Eigen::Isometry3d relative = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      relative.linear()(i, j) = from_rotation.col(i).dot(to_rotation.col(j));
    }
    relative.translation()(i) = from_rotation.col(i).dot(offset);
  }
  return relative;
}

void checkTrajectoryPair(const std::vector<Eigen::Isometry3d>& ground_truth,
                         const std::vector<Eigen::Isometry3d>& estimate)
{
  if (ground_truth.size() != estimate.size())
  {
    std::ostringstream why;
    why << "pose count mismatch: the ground truth has " << ground_truth.size() << " poses, the estimate "
        << estimate.size() << "; both need one pose per frame of the same sequence";
    throw std::runtime_error(why.str());
  }
  if (ground_truth.size() < 2)
  {
    throw std::runtime_error("need at least 2 poses to evaluate a trajectory, got " +
                             std::to_string(ground_truth.size()));
  }
}

}  // namespace msd_vo
