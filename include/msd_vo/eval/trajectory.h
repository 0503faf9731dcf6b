#ifndef MSD_VO_EVAL_TRAJECTORY_H
#define MSD_VO_EVAL_TRAJECTORY_H

#include <Eigen/Geometry>

#include <vector>

namespace msd_vo
{

/**
 * @brief Cumulative path length along a trajectory.
 * @param poses camera-to-world poses; only the translations (positions in the world frame [m]) are used
 * @return dist[i] = sum over k < i of |t_{k+1} - t_k| [m]; dist[0] = 0; same size as poses
 */
std::vector<double> trajectoryDistances(const std::vector<Eigen::Isometry3d>& poses);

/**
 * @brief Rotation angle of a rotation matrix [rad], in [0, pi].
 *
 * The same angle as the KITTI devkit's acos(clamp((trace(R) - 1) / 2, -1, 1)), computed as
 * atan2(|vee(R - R^T)| / 2, (trace(R) - 1) / 2), which keeps full precision near zero (acos loses
 * half the digits there: an identity computed with rounding gives about 1e-8 rad instead of 0).
 * @param rotation a rotation matrix (orthonormal, det +1)
 */
double rotationAngle(const Eigen::Matrix3d& rotation);

/**
 * @brief The pose of `to` in the frame of `from`: inverse(from) * to.
 *
 * R = R_from^T R_to and t = R_from^T (t_to - t_from), each entry a dot product of columns, so
 * relativePose(a, a) is exactly the identity's rotation part up to a symmetric rounding and
 * rotationAngle() of it is exactly 0 (identical trajectories give exactly zero error).
 * @param from, to camera-to-world poses (rotations orthonormal)
 */
Eigen::Isometry3d relativePose(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to);

/**
 * @brief Checks that ground truth and estimate can be compared frame by frame.
 * @param ground_truth camera-to-world poses of the ground truth
 * @param estimate camera-to-world poses of the estimate
 * @throws std::runtime_error when the counts differ or fewer than 2 poses are given
 */
void checkTrajectoryPair(const std::vector<Eigen::Isometry3d>& ground_truth,
                         const std::vector<Eigen::Isometry3d>& estimate);

}  // namespace msd_vo

#endif  // MSD_VO_EVAL_TRAJECTORY_H
