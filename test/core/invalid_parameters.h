#ifndef MSD_VO_TEST_CORE_INVALID_PARAMETERS_H
#define MSD_VO_TEST_CORE_INVALID_PARAMETERS_H

// Invalid values (YAML syntax, as given to --set) for every pipeline parameter, each set alone on
// top of the defaults. Shared by test/core/test_robustness.cpp (validate(), the StereoOdometry
// constructor) and test/tools/test_offline_faults.cpp (kitti_odometry --set exits 2).
//
// Every name of parameterNames() must have a row (the tests fail otherwise), so a new parameter
// cannot come without its range check. An empty list means every value of the type is valid
// (booleans, seeds). Doubles additionally get .nan and .inf in the tests.

#include <map>
#include <string>
#include <vector>

namespace msd_vo
{
namespace test
{

inline const std::map<std::string, std::vector<std::string>>& invalidParameterValues()
{
  static const std::map<std::string, std::vector<std::string>> table = {
    { "detector/fast_threshold", { "0", "255" } },
    { "detector/fast_threshold_low", { "0", "31" } },  // > detector/fast_threshold (30)
    { "detector/cell_size_px", { "0", "-40" } },
    { "detector/max_corners_per_cell", { "0" } },
    { "detector/min_corners_per_cell", { "-1", "8" } },  // > detector/max_corners_per_cell (7)
    { "detector/nonmax_suppression", {} },
    { "detector/threshold_reference_grey", { "-1", "256" } },
    { "descriptor/type", { "bogus" } },
    { "descriptor/patch_sizes", { "[]", "[8, 15, 25]", "[25, 15, 9]", "[1, 15, 25]" } },
    { "descriptor/sub_regions", { "0", "10" } },  // > the smallest patch (9)
    { "descriptor/patch_size", { "0", "24" } },
    { "matcher/kdtree_trees", { "0", "17" } },
    { "matcher/kdtree_checks", { "0" } },
    { "matcher/knn", { "1", "101" } },
    { "matcher/row_weight", { "-0.1", "1001" } },
    { "matcher/ratio", { "0", "1.5" } },
    { "matcher/mutual_check", {} },
    { "matcher/max_row_difference_px", { "-1" } },
    { "matcher/max_disparity_px", { "0", "-1" } },
    { "matcher/temporal_window_px", { "0", "201" } },  // > matcher/initial_window_px (200)
    { "matcher/initial_window_px", { "39" } },         // < matcher/temporal_window_px (40)
    { "matcher/seed", {} },
    { "bucketing/bucket_width_px", { "0" } },
    { "bucketing/bucket_height_px", { "0" } },
    { "bucketing/max_per_bucket", { "-1" } },
    { "refinement/enabled", {} },
    { "refinement/patch_radius_px", { "0", "16" } },
    { "refinement/max_shift_px", { "-1", "6" } },
    { "refinement/gain_change_threshold", { "-0.1" } },
    { "estimator/ransac_iterations", { "0" } },
    { "estimator/ransac_min_iterations", { "-1" } },
    { "estimator/ransac_confidence", { "0", "1.01" } },
    { "estimator/min_sample_spread_px", { "-1" } },
    { "estimator/inlier_threshold_px", { "0", "-1", "101" } },
    { "estimator/min_inliers", { "2", "13" } },  // > odometry/min_matches (12)
    { "estimator/max_iterations", { "0" } },
    { "estimator/convergence_step", { "0", "2" } },
    { "estimator/refinement_rounds", { "0" } },
    { "estimator/robust_final", {} },
    { "estimator/huber_threshold_px", { "0" } },
    { "estimator/covariance_scale", { "0" } },
    { "estimator/covariance_residual_exponent", { "-1", "11" } },
    { "estimator/max_point_information_share", { "0", "1.5" } },
    { "estimator/residual_std_floor_px", { "0" } },
    { "estimator/reference_noise_ratio", { "-1" } },
    { "estimator/joint_refinement", {} },
    { "estimator/estimate_disparity_offset", {} },
    { "estimator/estimate_right_scale", {} },
    { "estimator/seed", {} },
    { "odometry/reference_min_flow_px", { "-1" } },
    { "odometry/min_corners", { "2" } },
    { "odometry/min_matches", { "2", "7" } },  // < estimator/min_inliers (8)
    { "odometry/min_reference_stereo_matches", { "11" } },  // < odometry/min_matches (12)
    { "odometry/failure_variance", { "0", "1e13" } },
    { "odometry/parallel_stereo", {} },
    { "odometry/disparity_offset_px", { "6", "-6" } },
    { "odometry/disparity_offset_std_px", { "0" } },
    { "odometry/disparity_offset_max_information", { "1" } },  // < 1 / disparity_offset_std_px^2 (100)
    { "odometry/disparity_offset_min_px", { "-0.1", "6" } },
    { "odometry/right_scale_px", { "6", "-6" } },
    { "odometry/right_scale_std_px", { "0" } },
    { "odometry/right_scale_max_information", { "1", "1e13" } },  // < 1 / right_scale_std_px^2 (100), > 1e12
    { "odometry/right_scale_deadband_px", { "-0.1", "6" } },
    { "window/window_size", { "0", "101" } },
    { "window/anchor_tracks", {} },
    { "window/scale_track_patches", {} },
    { "window/prefer_tracked", {} },
    { "window/min_track_keyframes", { "1", "101", "9" } },
    { "window/outlier_threshold_px", { "-1", "1001" } },
    { "window/outlier_median_factor", { "-1", "1001" } },
    { "window/outlier_min_points", { "-1", "1000001" } },
    { "window/rejoin_tracks_px", { "-1", "101" } },
    { "window/rejoin_max_shift_px", { "-0.1", "101" } },
    { "window/loss", { "bogus" } },
    { "window/loss_scale_px", { "0" } },
    { "window/max_iterations", { "0" } },
    { "window/function_tolerance", { "0", "0.2" } },
    { "window/solver", { "gauss_newton" } },
    { "window/linear_solver", { "dense_qr" } },
    { "window/min_points", { "2" } },
    { "window/max_correction_m", { "0" } },
    { "window/max_correction_deg", { "0", "181" } },
    { "window/window_covariance", {} },
    { "window/covariance_scale", { "0" } },
    { "window/covariance_residual_exponent", { "-0.5", "10.5" } },
    { "imu/enabled", {} },
    { "imu/time_offset", { "-1.5", "2" } },
    { "imu/max_gap", { "0", "-0.1", "1.5" } },
    { "imu/max_rate", { "0", "-1", "1001" } },
    { "imu/bias_adaptation", { "-0.1", "1.5" } },
    { "imu/bias_min_inliers", { "-1", "1000001" } },
    { "imu/bias_max_residual", { "0", "2" } },
    { "imu/max_bias", { "0", "1.5" } },
  };
  return table;
}

}  // namespace test
}  // namespace msd_vo

#endif  // MSD_VO_TEST_CORE_INVALID_PARAMETERS_H
