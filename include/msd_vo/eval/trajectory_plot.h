#ifndef MSD_VO_EVAL_TRAJECTORY_PLOT_H
#define MSD_VO_EVAL_TRAJECTORY_PLOT_H

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Settings of the top-view trajectory plot.
struct TrajectoryPlotParams
{
  int width = 900;                 ///< image width [px], >= 200
  int height = 700;                ///< image height [px], >= 200
  std::string title;               ///< first line above the plot, e.g. the sequence name
  std::string subtitle;            ///< second line, e.g. the errors; omitted when empty
  std::string ground_truth_label = "ground truth";  ///< legend entry of the ground truth
  std::string estimate_label = "estimate";          ///< legend entry of the estimate
  int line_thickness = 2;          ///< trajectory line width [px]
};

/**
 * @brief Draws ground truth and estimate seen from above (x-z plane of the KITTI camera frame).
 *
 * Camera frame of frame 0: x right, y down, z forward. The image shows x to the right and z up,
 * with one scale for both axes, a grid labelled in metres, a legend and a start marker.
 * @param ground_truth camera-to-world poses of the ground truth [m]; may be empty if an estimate is given
 * @param estimate camera-to-world poses of the estimate [m]; empty to plot the ground truth only
 * @param params image size, title and labels
 * @return a 3-channel 8-bit BGR image of params.width x params.height
 * @throws std::runtime_error when both trajectories are empty or the size is below 200 x 200
 */
cv::Mat plotTrajectoryTopView(const std::vector<Eigen::Isometry3d>& ground_truth,
                              const std::vector<Eigen::Isometry3d>& estimate,
                              const TrajectoryPlotParams& params = TrajectoryPlotParams());

/// @brief Grid step for a plot axis: 1, 2 or 5 times a power of ten, so that about
///        @p target_lines grid lines span @p span.
double niceStep(double span, double target_lines);

/// @brief A tick label of @p value with as many decimals as @p step needs (never "-0").
std::string formatTick(double value, double step);

}  // namespace msd_vo

#endif  // MSD_VO_EVAL_TRAJECTORY_PLOT_H
