#ifndef MSD_VO_DATASET_POSE_FILE_H
#define MSD_VO_DATASET_POSE_FILE_H

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Reads a trajectory in the KITTI odometry pose format.
 *
 * One pose a line: 12 numbers, the 3x4 row-major matrix [R | t] of the pose
 * of the left camera of frame i in the frame of camera 0 (x right, y down,
 * z forward; t in metres). Blank lines are allowed at the end only.
 * @param path file to read
 * @return one pose per line, as given (not re-orthonormalised)
 * @throws std::runtime_error naming the file and line when the file is missing or empty, a line has
 *         another count of values, a value is not a finite number, or R is not a rotation
 *         (|R^T R - I| > 1e-4 or det R < 0)
 */
std::vector<Eigen::Isometry3d> readPoseFile(const std::string& path);

/**
 * @brief Writes a trajectory in the KITTI odometry pose format, atomically (see AtomicFile).
 *
 * Numbers are written in scientific notation with as many digits as it takes
 * to read back the same double exactly, independent of the C locale.
 * @param path file to write; its folder must exist
 * @param poses one pose per line (see readPoseFile)
 * @throws std::runtime_error naming the file when it cannot be written; nothing is left behind then
 */
void writePoseFile(const std::string& path, const std::vector<Eigen::Isometry3d>& poses);

/**
 * @brief Reads a text file into lines (shared by the KITTI text readers).
 *
 * A trailing '\r' (Windows line ends) is dropped from every line.
 * @throws std::runtime_error naming the file when it does not exist or cannot be read
 */
std::vector<std::string> readTextLines(const std::string& path);

/**
 * @brief Parses whitespace-separated numbers, independent of the C locale.
 * @param text the numbers
 * @param where prefix of error messages, e.g. "poses.txt:3"
 * @return the numbers in order; may hold NaN or infinity, the caller decides
 * @throws std::runtime_error "<where>: 'TOKEN' is not a number" on anything else
 */
std::vector<double> parseNumbers(const std::string& text, const std::string& where);

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_POSE_FILE_H
