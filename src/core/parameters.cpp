#include "msd_vo/core/parameters.h"

#include <sstream>

namespace msd_vo
{

void visitParameters(StereoOdometryParams& p, ParameterVisitor& v)
{
  DetectorParams& d = p.detector;
  v.visit("detector/fast_threshold", d.fast_threshold, "FAST intensity threshold [grey levels]");
  v.visit("detector/fast_threshold_low", d.fast_threshold_low,
          "FAST threshold used again in grid cells with too few corners [grey levels]");
  v.visit("detector/cell_size_px", d.cell_size_px, "grid cell edge [px]");
  v.visit("detector/max_corners_per_cell", d.max_corners_per_cell, "strongest corners kept per cell");
  v.visit("detector/min_corners_per_cell", d.min_corners_per_cell,
          "cells with fewer corners are searched again with fast_threshold_low");
  v.visit("detector/nonmax_suppression", d.nonmax_suppression, "FAST non-maximum suppression");
  v.visit("detector/threshold_reference_grey", d.threshold_reference_grey,
          "0: absolute thresholds; > 0: they hold for this mean grey and scale with each image's [grey levels]");

  DescriptorParams& m = p.descriptor;
  v.visit("descriptor/type", m.type,
          "descriptor of the corners: msd, gsurf, surf, sift or orb (orb is binary: Hamming distance)");
  v.visit("descriptor/patch_sizes", m.patch_sizes, "MSD patch side per scale [px], odd, ascending");
  v.visit("descriptor/sub_regions", m.sub_regions, "MSD sub-regions per patch side (3 -> 3x3)");
  v.visit("descriptor/patch_size", m.patch_size,
          "G-SURF, SURF, SIFT and ORB: side of the one square patch [px], odd (25 = MSD's largest)");

  MatcherParams& k = p.matcher;
  v.visit("matcher/kdtree_trees", k.kdtree_trees, "randomised kd-trees in the FLANN index");
  v.visit("matcher/kdtree_checks", k.kdtree_checks, "kd-tree leaves visited per query");
  v.visit("matcher/knn", k.knn, "neighbours fetched per query before the geometric constraints");
  v.visit("matcher/row_weight", k.row_weight, "weight of the image row in the kd-tree key [1/px]");
  v.visit("matcher/ratio", k.ratio, "ratio test: best < ratio * second best distance (1 = off)");
  v.visit("matcher/mutual_check", k.mutual_check, "one-to-one matches only");
  v.visit("matcher/max_row_difference_px", k.max_row_difference_px, "stereo row tolerance [px]");
  v.visit("matcher/max_disparity_px", k.max_disparity_px, "largest stereo disparity [px]");
  v.visit("matcher/temporal_window_px", k.temporal_window_px,
          "temporal search radius around the predicted position [px]");
  v.visit("matcher/initial_window_px", k.initial_window_px,
          "temporal search radius when no motion prediction exists [px]");
  v.visit("matcher/seed", k.seed, "seed of the kd-tree construction");

  BucketingParams& b = p.bucketing;
  v.visit("bucketing/bucket_width_px", b.bucket_width_px, "bucket width [px]");
  v.visit("bucketing/bucket_height_px", b.bucket_height_px, "bucket height [px]");
  v.visit("bucketing/max_per_bucket", b.max_per_bucket, "matches kept per bucket (0 = all)");

  RefinementParams& r = p.refinement;
  v.visit("refinement/enabled", r.enabled, "sub-pixel refinement of matched positions");
  v.visit("refinement/patch_radius_px", r.patch_radius_px, "refinement patch radius [px]");
  v.visit("refinement/max_shift_px", r.max_shift_px, "largest integer move of a refined position [px]");
  v.visit("refinement/gain_change_threshold", r.gain_change_threshold,
          "an image brighter or darker than the anchor image by this fraction or more is refined by normalised cross-correlation, not zero-mean SSD (0 = always)");

  EstimatorParams& e = p.estimator;
  v.visit("estimator/ransac_iterations", e.ransac_iterations, "largest number of RANSAC samples");
  v.visit("estimator/ransac_min_iterations", e.ransac_min_iterations, "samples drawn before RANSAC may stop early");
  v.visit("estimator/ransac_confidence", e.ransac_confidence, "RANSAC stopping confidence (1 = never stop early)");
  v.visit("estimator/min_sample_spread_px", e.min_sample_spread_px,
          "minimal triangle height of a RANSAC sample in the image [px]");
  v.visit("estimator/inlier_threshold_px", e.inlier_threshold_px, "inlier reprojection error bound [px]");
  v.visit("estimator/min_inliers", e.min_inliers, "fewer inliers fail the frame");
  v.visit("estimator/max_iterations", e.max_iterations, "Gauss-Newton iterations per solve");
  v.visit("estimator/convergence_step", e.convergence_step, "Gauss-Newton step that counts as converged");
  v.visit("estimator/refinement_rounds", e.refinement_rounds, "solve / re-select inlier rounds after RANSAC");
  v.visit("estimator/robust_final", e.robust_final, "Huber weights in the final refinement");
  v.visit("estimator/huber_threshold_px", e.huber_threshold_px, "Huber kernel width [px]");
  v.visit("estimator/covariance_scale", e.covariance_scale,
          "factor applied to the motion covariance at a residual of 0.2 px");
  v.visit("estimator/covariance_residual_exponent", e.covariance_residual_exponent,
          "the factor grows as (residual / 0.2 px) to this power (0 = constant)");
  v.visit("estimator/max_point_information_share", e.max_point_information_share,
          "a motion that owes more than this share of its information along some direction to one point fails "
          "(1: no check)");
  v.visit("estimator/residual_std_floor_px", e.residual_std_floor_px,
          "lower bound of the residual standard deviation in the covariance [px]");
  v.visit("estimator/reference_noise_ratio", e.reference_noise_ratio,
          "reference-frame pixel noise relative to current-frame noise, propagated through triangulation (0 = off)");
  v.visit("estimator/joint_refinement", e.joint_refinement,
          "final Gauss-Newton over the motion and the 3-D points with all four observations");
  v.visit("estimator/estimate_disparity_offset", e.estimate_disparity_offset,
          "estimate a disparity offset of the rectified pair with the motion (needs joint_refinement)");
  v.visit("estimator/estimate_right_scale", e.estimate_right_scale,
          "also estimate a scale error of the right image about cx, as a left/right focal length ratio gives (needs estimate_disparity_offset)");
  v.visit("estimator/seed", e.seed, "RANSAC random seed");

  OdometryParams& o = p.odometry;
  v.visit("odometry/reference_min_flow_px", o.reference_min_flow_px,
          "the reference frame is kept while the median image motion is below this [px]");
  v.visit("odometry/min_corners", o.min_corners, "fewer corners in either image fail the frame");
  v.visit("odometry/min_matches", o.min_matches, "fewer circular matches fail the frame");
  v.visit("odometry/min_reference_stereo_matches", o.min_reference_stereo_matches,
          "a failed frame with this many stereo matches becomes the reference");
  v.visit("odometry/failure_variance", o.failure_variance,
          "variance of each motion component on a failed frame [m^2, rad^2]");
  v.visit("odometry/parallel_stereo", o.parallel_stereo, "process the left and right image on two threads");
  v.visit("odometry/disparity_offset_px", o.disparity_offset_px,
          "initial disparity offset of the rectified pair: right-image u is corrected by minus this [px]");
  v.visit("odometry/disparity_offset_std_px", o.disparity_offset_std_px,
          "uncertainty (1 sigma) of the initial disparity offset [px]");
  v.visit("odometry/disparity_offset_max_information", o.disparity_offset_max_information,
          "bound on the accumulated information of the learnt disparity offset [1/px^2]");
  v.visit("odometry/disparity_offset_min_px", o.disparity_offset_min_px,
          "the learnt disparity offset is applied only while it differs from disparity_offset_px by more than this [px]");
  v.visit("odometry/right_scale_px", o.right_scale_px,
          "initial right-image scale correction: right-image u is moved by minus this times (u - cx) / cx [px]");
  v.visit("odometry/right_scale_std_px", o.right_scale_std_px,
          "uncertainty (1 sigma) of the initial right-image scale correction [px]");
  v.visit("odometry/right_scale_max_information", o.right_scale_max_information,
          "bound on the accumulated information of the learnt right-image scale correction [1/px^2]");
  v.visit("odometry/right_scale_deadband_px", o.right_scale_deadband_px,
          "the learnt right-image scale correction is applied only by what it exceeds this by [px]");

  WindowParams& w = p.window;
  v.visit("window/window_size", w.window_size,
          "keyframes refined together by the local bundle adjustment (1 = off: frame-to-frame only)");
  v.visit("window/anchor_tracks", w.anchor_tracks,
          "refine each observation of a track against its patch where it was born");
  v.visit("window/scale_track_patches", w.scale_track_patches,
          "... with the patch scaled by the disparity ratio, as the point looks larger or smaller");
  v.visit("window/prefer_tracked", w.prefer_tracked,
          "bucketing keeps already tracked matches first (the longest tracks first)");
  v.visit("window/min_track_keyframes", w.min_track_keyframes,
          "a track enters the refinement when this many of the window's keyframes have seen it");
  v.visit("window/outlier_threshold_px", w.outlier_threshold_px,
          "a track with a larger reprojection error after a refinement leaves the window (0 = keep all) [px]");
  v.visit("window/outlier_median_factor", w.outlier_median_factor,
          "an observation with a reprojection error above this many times the window's median leaves it (0 = keep all)");
  v.visit("window/outlier_min_points", w.outlier_min_points,
          "... only in a window of at least this many points (0 = every window) [count]");
  v.visit("window/rejoin_tracks_px", w.rejoin_tracks_px,
          "an untracked inlier continues a window track whose point projects this close in its reference keyframe (0 = off) [px]");
  v.visit("window/rejoin_max_shift_px", w.rejoin_max_shift_px,
          "... if the track's patch finds the reference observation within this of the frame pair's refinement [px]");
  v.visit("window/loss", w.loss, "robust loss of the window's reprojection error: huber, cauchy or none");
  v.visit("window/loss_scale_px", w.loss_scale_px, "scale of the robust loss [px]");
  v.visit("window/max_iterations", w.max_iterations, "solver iterations per window refinement");
  v.visit("window/function_tolerance", w.function_tolerance,
          "converged when an iteration changes the cost by less than this fraction");
  v.visit("window/solver", w.solver,
          "ceres (Ceres' Levenberg-Marquardt) or own_schur (msd_vo's own, on the reduced camera system)");
  v.visit("window/linear_solver", w.linear_solver, "dense_schur or sparse_schur (with window/solver ceres)");
  v.visit("window/min_points", w.min_points,
          "fewer points seen twice (or newest-keyframe observations) keep the frame-to-frame estimate");
  v.visit("window/max_correction_m", w.max_correction_m,
          "a refinement moving the newest keyframe farther is refused [m]");
  v.visit("window/max_correction_deg", w.max_correction_deg,
          "a refinement turning the newest keyframe more is refused [deg]");
  v.visit("window/window_covariance", w.window_covariance,
          "a refined keyframe's motion covariance from the window's marginal");
  v.visit("window/covariance_scale", w.covariance_scale,
          "factor applied to the window's motion covariance at a residual of 0.2 px");
  v.visit("window/covariance_residual_exponent", w.covariance_residual_exponent,
          "the factor grows as (residual / 0.2 px) to this power (0 = constant)");
  ImuParams& i = p.imu;
  v.visit("imu/enabled", i.enabled,
          "rotation of the motion prediction from the gyro (needs gyro samples); false: constant velocity only");
  v.visit("imu/time_offset", i.time_offset, "camera time = IMU stamp + time_offset [s]");
  v.visit("imu/max_gap", i.max_gap,
          "longest stretch without a gyro sample that is bridged; longer: constant velocity instead [s]");
  v.visit("imu/max_rate", i.max_rate, "gyro samples beyond this on an axis are rejected (sensor range) [rad/s]");
  v.visit("imu/bias_adaptation", i.bias_adaptation,
          "weight of one frame in the gyro bias estimate: the mean of the first 1/weight frames, then an "
          "exponential average (0: no bias estimate)");
  v.visit("imu/bias_min_inliers", i.bias_min_inliers, "frames with fewer inliers do not update the gyro bias");
  v.visit("imu/bias_max_residual", i.bias_max_residual,
          "frames whose gyro and visual rotation differ by more do not update the gyro bias [rad]");
  v.visit("imu/max_bias", i.max_bias, "bound of the gyro bias estimate on each axis [rad/s]");
}

namespace
{

class NameCollector : public ParameterVisitor
{
public:
  void visit(const std::string& name, bool&, const char*) override
  {
    names.push_back(name);
  }
  void visit(const std::string& name, int&, const char*) override
  {
    names.push_back(name);
  }
  void visit(const std::string& name, unsigned int&, const char*) override
  {
    names.push_back(name);
  }
  void visit(const std::string& name, double&, const char*) override
  {
    names.push_back(name);
  }
  void visit(const std::string& name, std::vector<int>&, const char*) override
  {
    names.push_back(name);
  }
  void visit(const std::string& name, std::string&, const char*) override
  {
    names.push_back(name);
  }
  std::vector<std::string> names;
};

/// Writes the parameters as nested YAML, one section per stage.
class YamlPrinter : public ParameterVisitor
{
public:
  explicit YamlPrinter(bool with_descriptions) : with_descriptions_(with_descriptions)
  {
  }

  void visit(const std::string& name, bool& value, const char* description) override
  {
    key(name, description) << (value ? "true" : "false") << "\n";
  }
  void visit(const std::string& name, int& value, const char* description) override
  {
    key(name, description) << value << "\n";
  }
  void visit(const std::string& name, unsigned int& value, const char* description) override
  {
    key(name, description) << value << "\n";
  }
  void visit(const std::string& name, double& value, const char* description) override
  {
    key(name, description) << formatDouble(value) << "\n";
  }
  void visit(const std::string& name, std::vector<int>& value, const char* description) override
  {
    std::ostream& os = key(name, description);
    os << "[";
    for (std::size_t i = 0; i < value.size(); ++i)
      os << (i ? ", " : "") << value[i];
    os << "]\n";
  }
  void visit(const std::string& name, std::string& value, const char* description) override
  {
    // Plain scalars only (the descriptor names); anything else is quoted so YAML reads it back as given.
    const bool plain = !value.empty() && value.find_first_not_of("abcdefghijklmnopqrstuvwxyz_") == std::string::npos &&
                       value != "true" && value != "false" && value != "yes" && value != "no" && value != "on" &&
                       value != "off" && value != "null";
    key(name, description) << (plain ? value : quoted(value)) << "\n";
  }

  std::ostringstream out;

private:
  std::ostream& key(const std::string& name, const char* description)
  {
    const std::size_t slash = name.find('/');
    const std::string section = name.substr(0, slash);
    if (section != section_)
    {
      out << (section_.empty() ? "" : "\n") << section << ":\n";
      section_ = section;
    }
    if (with_descriptions_)
      out << "  # " << description << "\n";
    out << "  " << name.substr(slash + 1) << ": ";
    return out;
  }

  // Shortest text that reads back to the same double, always with a decimal point: YAML 1.1
  // (rosparam) reads "1e-08" as a string, "1.0e-08" as a number.
  static std::string formatDouble(double value)
  {
    std::string text;
    for (int precision = 6; precision <= 17; ++precision)
    {
      std::ostringstream candidate;
      candidate.precision(precision);
      candidate << value;
      text = candidate.str();
      if (std::stod(text) == value)
        break;
    }
    if (text.find_first_of(".ni") == std::string::npos)  // not nan / inf
    {
      const std::size_t exponent = text.find('e');
      text.insert(exponent == std::string::npos ? text.size() : exponent, ".0");
    }
    return text;
  }

  static std::string quoted(const std::string& value)
  {
    std::string text = "\"";
    for (const char c : value)
    {
      if (c == '"' || c == '\\')
        text += '\\';
      text += c;
    }
    return text + "\"";
  }

  bool with_descriptions_;
  std::string section_;
};

}  // namespace

std::vector<std::string> parameterNames()
{
  StereoOdometryParams defaults;
  NameCollector collector;
  visitParameters(defaults, collector);
  return collector.names;
}

std::string formatParameters(const StereoOdometryParams& params, bool with_descriptions)
{
  StereoOdometryParams copy = params;
  YamlPrinter printer(with_descriptions);
  visitParameters(copy, printer);
  return printer.out.str();
}

}  // namespace msd_vo
