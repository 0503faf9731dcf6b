#include "msd_vo/core/stereo_odometry.h"

#include "msd_vo/core/parameter_check.h"
#include "msd_vo/core/se3.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace msd_vo
{

namespace
{

using Clock = std::chrono::steady_clock;

double millisecondsSince(Clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// The motion @p motion scaled to a fraction @p s of its time step (rotation angle and translation).
Eigen::Isometry3d scaleMotion(const Eigen::Isometry3d& motion, double s)
{
  Eigen::AngleAxisd rotation(motion.linear());
  rotation.angle() *= s;
  Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
  scaled.linear() = rotation.toRotationMatrix();
  scaled.translation() = motion.translation() * s;
  return scaled;
}

TrackingStatus trackingStatusOf(EstimateStatus status)
{
  switch (status)
  {
    case EstimateStatus::Ok:
      return TrackingStatus::Ok;
    case EstimateStatus::TooFewCorrespondences:
      return TrackingStatus::TooFewMatches;
    case EstimateStatus::RansacFailed:
      return TrackingStatus::RansacFailed;
    case EstimateStatus::NotConverged:
      return TrackingStatus::NotConverged;
    case EstimateStatus::Unverifiable:
      return TrackingStatus::UnverifiableMotion;
    case EstimateStatus::InvalidInput:
      break;
  }
  return TrackingStatus::InvalidInput;
}

/// The learnt right-image scale correction as applied: only by what its size exceeds the
/// deadband by (OdometryParams::right_scale_deadband_px).
double appliedRightScale(double learnt, double deadband)
{
  if (learnt > deadband)
    return learnt - deadband;
  if (learnt < -deadband)
    return learnt + deadband;
  return 0.0;
}

/// A right-image u corrected by the right-image scale correction @p scale [px at u = 0].
template <typename Real>
Real scaleCorrected(Real u, double scale, double cx)
{
  return scale == 0.0 ? u : static_cast<Real>(u - scale * (u - cx) / cx);
}

/// The learnt disparity offset as applied: the configured one until the learnt one differs from it
/// by more than OdometryParams::disparity_offset_min_px.
double appliedDisparityOffset(double learnt, const OdometryParams& params)
{
  return std::abs(learnt - params.disparity_offset_px) > params.disparity_offset_min_px ? learnt
                                                                                        : params.disparity_offset_px;
}

}  // namespace

const char* toString(TrackingStatus status)
{
  switch (status)
  {
    case TrackingStatus::Ok:
      return "ok";
    case TrackingStatus::FirstFrame:
      return "first_frame";
    case TrackingStatus::InvalidInput:
      return "invalid_input";
    case TrackingStatus::TooFewCorners:
      return "too_few_corners";
    case TrackingStatus::TooFewMatches:
      return "too_few_matches";
    case TrackingStatus::RansacFailed:
      return "ransac_failed";
    case TrackingStatus::NotConverged:
      return "not_converged";
    case TrackingStatus::UnverifiableMotion:
      return "unverifiable_motion";
  }
  return "unknown";
}

std::string OdometryParams::validate() const
{
  // Upper bounds keep the failure covariance (added up over a long outage) and the offset
  // information (1 / std^2) finite.
  ParameterCheck check;
  check.inRange("odometry/reference_min_flow_px", reference_min_flow_px, 0.0, 1000.0)
      .inRange("odometry/min_corners", min_corners, 3, 1000000)
      .inRange("odometry/min_matches", min_matches, 3, 1000000)
      .rule(min_reference_stereo_matches >= min_matches && min_reference_stereo_matches <= 1000000,
            "odometry/min_reference_stereo_matches", min_reference_stereo_matches,
            "must be in [odometry/min_matches = " + ParameterCheck::text(min_matches) + ", 1000000]")
      .inRangeAbove("odometry/failure_variance", failure_variance, 0.0, 1e12)
      .inRange("odometry/disparity_offset_px", disparity_offset_px, -5.0, 5.0)
      .inRange("odometry/disparity_offset_std_px", disparity_offset_std_px, 1e-6, 100.0)
      .inRange("odometry/disparity_offset_min_px", disparity_offset_min_px, 0.0, 5.0)
      .inRange("odometry/right_scale_px", right_scale_px, -5.0, 5.0)
      .inRange("odometry/right_scale_std_px", right_scale_std_px, 1e-6, 100.0)
      .inRange("odometry/right_scale_deadband_px", right_scale_deadband_px, 0.0, 5.0);
  if (!check.ok())
    return check.message();
  // A learnt value's information bound is at least its prior's.
  const auto check_bound = [&check](const char* name, double max_information, const std::string& std_name,
                                    double std_px) {
    const double prior_information = 1.0 / (std_px * std_px);
    check.rule(std::isfinite(max_information) && max_information >= prior_information && max_information <= 1e12,
               name, max_information,
               "must be in [1 / " + std_name + "^2 = " + ParameterCheck::text(prior_information) + ", 1e12]");
  };
  check_bound("odometry/disparity_offset_max_information", disparity_offset_max_information,
              "odometry/disparity_offset_std_px", disparity_offset_std_px);
  check_bound("odometry/right_scale_max_information", right_scale_max_information, "odometry/right_scale_std_px",
              right_scale_std_px);
  return check.message();
}

std::string StereoOdometryParams::validate() const
{
  for (const std::string& why : { detector.validate(), descriptor.validate(), matcher.validate(),
                                  bucketing.validate(), refinement.validate(), estimator.validate(),
                                  odometry.validate(), window.validate(), imu.validate() })
  {
    if (!why.empty())
      return why;
  }
  ParameterCheck check;
  check.rule(odometry.min_matches >= estimator.min_inliers, "odometry/min_matches", odometry.min_matches,
             "must be >= estimator/min_inliers = " + ParameterCheck::text(estimator.min_inliers) +
                 " (a frame with fewer matches cannot have enough inliers)");
  return check.message();
}

struct StereoOdometry::Frame
{
  cv::Mat image[2];
  ImageFeatures features[2];
  cv::Mat descriptor_storage[2];
  std::vector<StereoPair> stereo;
  std::vector<int> track_id;   // per left keypoint: its feature track, -1 none yet
  std::vector<int> track_age;  // per left keypoint: frames the track has been matched through
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Covariance6d pose_covariance = Covariance6d::Zero();
  double exposure = 1.0;  // brightness gain relative to the first frame, chained through the references
};

// Detection and description of one camera's image; the left and right workers share nothing,
// so they can run on two threads.
struct StereoOdometry::ImageWorker
{
  ImageWorker(const DetectorParams& detector_params, const DescriptorParams& descriptor_params)
    : detector(detector_params), descriptor(makeDescriptorExtractor(descriptor_params))
  {
  }

  void run(const cv::Mat& image, ImageFeatures& features, cv::Mat& storage)
  {
    const Clock::time_point start = Clock::now();
    detector.detect(image, descriptor->borderPx(), features.keypoints);
    detect_ms = millisecondsSince(start);
    const Clock::time_point described = Clock::now();
    // The descriptors live in rows of a buffer that only grows: no reallocation (and page
    // faults) every time the corner count changes.
    const int rows = static_cast<int>(features.keypoints.size());
    const int cols = descriptor->dimension();
    const int type = descriptor->descriptorType();
    if (storage.rows < rows || storage.cols != cols || storage.type() != type)
      storage.create(std::max(rows, storage.rows + storage.rows / 2), cols, type);
    features.descriptors = storage.rowRange(0, rows);
    descriptor->setImage(image);
    descriptor->describe(features.keypoints, features.descriptors);
    describe_ms = millisecondsSince(described);
  }

  FeatureDetector detector;
  std::unique_ptr<DescriptorExtractor> descriptor;
  double detect_ms = 0.0;
  double describe_ms = 0.0;
};

StereoOdometry::StereoOdometry(const StereoCamera& camera, const StereoOdometryParams& params)
  : current_(std::make_unique<Frame>()), reference_(std::make_unique<Frame>())
{
  const std::string bad_camera = camera.validate();
  if (!bad_camera.empty())
    throw std::invalid_argument(bad_camera);
  camera_ = camera;
  setParams(params);
}

StereoOdometry::~StereoOdometry() = default;

void StereoOdometry::setParams(const StereoOdometryParams& params)
{
  const std::string bad = params.validate();
  if (!bad.empty())
    throw std::invalid_argument(bad);
  params_ = params;
  for (auto& worker : workers_)
    worker = std::make_unique<ImageWorker>(params_.detector, params_.descriptor);
  matcher_ = std::make_unique<CircleMatcher>(params_.matcher, params_.descriptor.kdTreeScales());
  estimator_ = std::make_unique<StereoMotionEstimator>(params_.estimator);
  window_ = std::make_unique<SlidingWindow>(params_.window);
  gyro_.setParams(params_.imu);  // keeps the samples that came so far
  restartTracking();
}

void StereoOdometry::setCamera(const StereoCamera& camera)
{
  const std::string bad = camera.validate();
  if (!bad.empty())
    throw std::invalid_argument(bad);
  if (camera.fx == camera_.fx && camera.fy == camera_.fy && camera.cx == camera_.cx && camera.cy == camera_.cy &&
      camera.baseline == camera_.baseline)
    return;
  camera_ = camera;
  restartTracking();
}

void StereoOdometry::restartTracking()
{
  has_reference_ = false;
  has_last_frame_ = false;
  has_velocity_ = false;
  if (window_)
    window_->clear();
  last_frame_visual_ = false;
  // Like the disparity offset, the gyro bias is learnt again (the samples stay: they are the IMU's
  // stream, which goes on).
  gyro_.resetBias();
  // The learnt disparity offset starts again from its prior too: a restarted run (a looping
  // bag, ~reset_pose) must give the same trajectory as a fresh one.
  disparity_offset_ = params_.odometry.disparity_offset_px;
  disparity_offset_information_ = 1.0 / (params_.odometry.disparity_offset_std_px * params_.odometry.disparity_offset_std_px);
  right_scale_ = params_.odometry.right_scale_px;
  right_scale_information_ = 1.0 / (params_.odometry.right_scale_std_px * params_.odometry.right_scale_std_px);
}

void StereoOdometry::reset()
{
  restartTracking();
  pose_ = Eigen::Isometry3d::Identity();
  pose_covariance_.setZero();
}

void StereoOdometry::setPose(const Eigen::Isometry3d& pose)
{
  if (has_reference_)
  {
    reference_->pose = orthonormalized(pose * pose_.inverse() * reference_->pose);
    reference_->pose_covariance.setZero();
  }
  if (window_->enabled())
    window_->transform(pose * pose_.inverse());
  pose_ = orthonormalized(pose);
  pose_covariance_.setZero();
}

std::string StereoOdometry::checkInput(const cv::Mat& left, const cv::Mat& right, double stamp) const
{
  std::ostringstream why;
  const int min_side = 2 * workers_[0]->descriptor->borderPx() + 1;
  if (left.empty() || right.empty())
    why << (left.empty() ? "left" : "right") << " image is empty";
  else if (left.type() != CV_8UC1 || right.type() != CV_8UC1)
    why << (left.type() != CV_8UC1 ? "left" : "right") << " image is not 8-bit grey (CV_8UC1); convert it first";
  else if (left.size() != right.size())
    why << "left and right images differ in size (" << left.cols << "x" << left.rows << " vs " << right.cols << "x"
        << right.rows << ")";
  else if (left.cols < min_side || left.rows < min_side)
    why << "images of " << left.cols << "x" << left.rows << " px are too small for the descriptor patch (need at least "
        << min_side << " px each way)";
  else if (!std::isfinite(stamp))
    why << "stamp is not finite";
  else if (has_last_frame_ && stamp == last_stamp_)
    why << "stamp " << std::fixed << std::setprecision(9) << stamp << " s repeats the previous frame's";
  return why.str();
}

void StereoOdometry::extractFeatures(FrameResult& result)
{
  if (params_.odometry.parallel_stereo)
  {
    std::thread right_thread(
        [this] { workers_[1]->run(current_->image[1], current_->features[1], current_->descriptor_storage[1]); });
    workers_[0]->run(current_->image[0], current_->features[0], current_->descriptor_storage[0]);
    right_thread.join();
    result.times.detect_ms = std::max(workers_[0]->detect_ms, workers_[1]->detect_ms);
    result.times.describe_ms = std::max(workers_[0]->describe_ms, workers_[1]->describe_ms);
  }
  else
  {
    for (int camera = 0; camera < 2; ++camera)
      workers_[camera]->run(current_->image[camera], current_->features[camera], current_->descriptor_storage[camera]);
    result.times.detect_ms = workers_[0]->detect_ms + workers_[1]->detect_ms;
    result.times.describe_ms = workers_[0]->describe_ms + workers_[1]->describe_ms;
  }
  result.counts.corners_left = static_cast<int>(current_->features[0].size());
  result.counts.corners_right = static_cast<int>(current_->features[1].size());
}

FrameResult StereoOdometry::process(const cv::Mat& left, const cv::Mat& right, double stamp)
{
  const Clock::time_point start = Clock::now();
  FrameResult result;
  result.stamp = stamp;
  result.disparity_offset_px = disparity_offset_;
  result.right_scale_px = right_scale_;
  result.pose = pose_;
  result.pose_covariance = pose_covariance_;
  result.motion_covariance = Covariance6d::Identity() * params_.odometry.failure_variance;

  result.gyro_bias = gyro_.bias();
  result.reason = checkInput(left, right, stamp);
  if (!result.reason.empty())
  {
    result.status = TrackingStatus::InvalidInput;
    result.times.total_ms = millisecondsSince(start);
    return result;
  }
  std::string restart_reason;
  if (has_last_frame_ && stamp < last_stamp_)
  {
    std::ostringstream why;
    why << std::fixed << std::setprecision(9) << "time went backwards (" << last_stamp_ << " s -> " << stamp
        << " s): odometry reset";
    restart_reason = why.str();
    reset();
    result.pose = pose_;
    result.pose_covariance = pose_covariance_;
  }
  predictMotion(stamp);
  result.prediction = prediction_;
  result.prediction_reason = prediction_reason_;
  result.predicted_motion = predicted_motion_;
  left.copyTo(current_->image[0]);
  right.copyTo(current_->image[1]);
  current_->exposure = has_reference_ ? reference_->exposure : 1.0;  // until measured
  brightness_ratio_[0] = brightness_ratio_[1] = brightness_ratio_[2] = 1.0;

  extractFeatures(result);
  current_->track_id.assign(current_->features[0].size(), -1);
  current_->track_age.assign(current_->features[0].size(), 0);
  current_->stereo.clear();  // an older frame's pairs: they must not make a frame without corners the reference
  const Clock::time_point matching = Clock::now();
  if (result.counts.corners_left < params_.odometry.min_corners ||
      result.counts.corners_right < params_.odometry.min_corners)
  {
    std::ostringstream why;
    why << "too few corners (left " << result.counts.corners_left << ", right " << result.counts.corners_right
        << ", need " << params_.odometry.min_corners << "): textureless, dark or blurred images?";
    fail(result, TrackingStatus::TooFewCorners, why.str());
    result.times.total_ms = millisecondsSince(start);
    return result;
  }
  matcher_->indexCurrentLeft(current_->features[0]);
  matcher_->matchStereo(current_->features[1], current_->stereo);
  result.counts.stereo_matches = static_cast<int>(current_->stereo.size());

  if (!has_last_frame_)
  {
    result.status = TrackingStatus::FirstFrame;
    result.reason = restart_reason;
    result.motion_covariance.setZero();
    result.times.match_ms = millisecondsSince(matching);
    finish(result, pose_, Eigen::Isometry3d::Identity());
    makeReference(result);
    result.times.total_ms = millisecondsSince(start);
    return result;
  }
  if (!has_reference_)
  {
    result.times.match_ms = millisecondsSince(matching);
    fail(result, TrackingStatus::TooFewMatches, "no usable reference frame yet (the previous frames had too few stereo matches)");
    result.times.total_ms = millisecondsSince(start);
    return result;
  }

  Eigen::Isometry3d prior;
  predictReference(predicted_, prior);
  const double window =
      has_velocity_ ? params_.matcher.temporal_window_px : params_.matcher.initial_window_px;
  result.counts.temporal_matches = matcher_->matchCircle(reference_->features[0], reference_->features[1],
                                                         reference_->stereo, predicted_, window, current_->features[1],
                                                         current_->stereo,
                                                         quads_);
  result.counts.circular_matches = static_cast<int>(quads_.size());
  if (window_->enabled() && params_.window.prefer_tracked)
  {
    // Bucketing keeps the most similar matches of a block first; with the window, the features
    // already tracked (the longest tracks first) go before them, so that tracks grow longer.
    for (QuadMatch& quad : quads_)
      quad.distance -= 1000.0f * static_cast<float>(reference_->track_age[quad.left_ref]);
  }
  selectBuckets(quads_, current_->features[0], current_->image[0].size(), params_.bucketing, bucketed_);
  buildCorrespondences(bucketed_);
  result.exposure_change = 1.0 / brightness_ratio_[0];
  current_->exposure = reference_->exposure * result.exposure_change;
  result.counts.bucketed_matches = static_cast<int>(correspondences_.size());
  result.times.match_ms = millisecondsSince(matching);

  const Clock::time_point estimating = Clock::now();
  if (result.counts.bucketed_matches < params_.odometry.min_matches)
  {
    std::ostringstream why;
    why << "too few circular matches (" << result.counts.bucketed_matches << ", need "
        << params_.odometry.min_matches << ")";
    fail(result, TrackingStatus::TooFewMatches, why.str());
    result.times.estimate_ms = millisecondsSince(estimating);
    result.times.total_ms = millisecondsSince(start);
    return result;
  }
  // The priors are relative to the corrections the correspondences carry (below its threshold the
  // learnt offset is not applied, within its deadband the learnt scale).
  const MotionEstimate estimate = estimator_->estimate(
      camera_, correspondences_, prior,
      CorrectionPrior{ disparity_offset_ - correspondence_offset_, disparity_offset_information_ },
      CorrectionPrior{ right_scale_ - correspondence_scale_, right_scale_information_ });
  result.counts.inliers = static_cast<int>(estimate.inliers.size());
  result.point_share = estimate.largest_point_share;
  if (estimate.status == EstimateStatus::Unverifiable && prediction_ != PredictionSource::None)
  {
    // The far points that remain still measure the rotation; the translation is the prediction's.
    std::vector<int> candidates;
    for (int i : estimate.inliers)
    {
      if (i != estimate.dominant_point)
        candidates.push_back(i);
    }
    const MotionEstimate rotation = estimator_->estimateRotation(camera_, correspondences_, candidates, prior);
    result.counts.inliers = static_cast<int>(rotation.inliers.size());
    if (rotation.status == EstimateStatus::Ok)
      fail(result, TrackingStatus::UnverifiableMotion,
           estimate.reason + "; the rotation is measured from the other points, the translation predicted", &rotation);
    else
      fail(result, TrackingStatus::UnverifiableMotion, estimate.reason + "; " + rotation.reason);
    result.times.estimate_ms = millisecondsSince(estimating);
    result.times.total_ms = millisecondsSince(start);
    return result;
  }
  if (estimate.status != EstimateStatus::Ok)
  {
    fail(result, trackingStatusOf(estimate.status), estimate.reason);
    result.times.estimate_ms = millisecondsSince(estimating);
    result.times.total_ms = millisecondsSince(start);
    return result;
  }

  // The estimator's covariance is of a left perturbation of cur_from_ref; to first order that is
  // (minus) a right perturbation of its inverse, ref_from_cur, in the current camera frame.
  const Eigen::Isometry3d ref_from_cur = orthonormalized(estimate.cur_from_ref).inverse();
  Eigen::Isometry3d pose = orthonormalized(reference_->pose * ref_from_cur);
  const Covariance6d ad = adjoint(estimate.cur_from_ref);
  result.status = TrackingStatus::Ok;
  if (estimate.disparity_offset_information > 0.0)
  {
    // The estimator returns the correction relative to the offset applied, with the earlier frames
    // as its prior: adopt it, and add this frame's information, bounded so that the estimate keeps
    // following slow changes.
    disparity_offset_ = correspondence_offset_ + estimate.disparity_offset_px;
    disparity_offset_information_ = std::min(disparity_offset_information_ + estimate.disparity_offset_information,
                                             params_.odometry.disparity_offset_max_information);
  }
  if (estimate.right_scale_information > 0.0)
  {
    // The same for the right-image scale, whose correction is relative to the one applied.
    right_scale_ = correspondence_scale_ + estimate.right_scale_px;
    right_scale_information_ = std::min(right_scale_information_ + estimate.right_scale_information,
                                        params_.odometry.right_scale_max_information);
  }
  result.motion_covariance = estimate.covariance;
  result.pose_covariance = ad * reference_->pose_covariance * ad.transpose() + estimate.covariance;

  std::vector<float> flow;
  flow.reserve(estimate.inliers.size());
  result.inlier_points.reserve(estimate.inliers.size());
  for (int i : estimate.inliers)
  {
    const StereoCorrespondence& c = correspondences_[i];
    result.inlier_points.push_back(estimate.cur_from_ref * c.point_ref);
    result.inlier_pixels_current.emplace_back(static_cast<float>(c.left.x()), static_cast<float>(c.left.y()));
    result.inlier_pixels_reference.push_back(reference_pixels_[i]);
    flow.push_back((result.inlier_pixels_current.back() - reference_pixels_[i]).norm());
  }
  std::nth_element(flow.begin(), flow.begin() + flow.size() / 2, flow.end());
  const double median_flow = flow.empty() ? 0.0 : flow[flow.size() / 2];
  const bool keyframe = median_flow >= params_.odometry.reference_min_flow_px;
  trackAndRefine(estimate, keyframe, &pose, result);

  const double dt = stamp - last_stamp_;
  const Eigen::Isometry3d motion = orthonormalized(pose_.inverse() * pose);
  // Only a well-tracked frame after another image-based one tells the gyro its bias.
  if (params_.imu.enabled && last_frame_visual_ && result.counts.inliers >= params_.imu.bias_min_inliers)
    gyro_.updateBias(last_stamp_, stamp, Eigen::Quaterniond(motion.linear()));
  finish(result, pose, motion);
  last_frame_visual_ = true;
  last_motion_ = motion;
  last_motion_dt_ = dt;
  has_velocity_ = true;
  if (keyframe)
    makeReference(result);
  result.disparity_offset_px = disparity_offset_;
  result.right_scale_px = right_scale_;
  result.times.estimate_ms = millisecondsSince(estimating) - result.times.window_ms;
  result.times.total_ms = millisecondsSince(start);
  return result;
}

Eigen::Isometry3d StereoOdometry::constantVelocityMotion(double stamp) const
{
  if (!has_velocity_ || !(last_motion_dt_ > 0.0))
    return Eigen::Isometry3d::Identity();
  // The last good motion, scaled to this frame's time step (dropped frames make it longer); the
  // clamp keeps a long gap from extrapolating far.
  const double scale = std::min(3.0, (stamp - last_stamp_) / last_motion_dt_);
  return scaleMotion(last_motion_, scale);
}

void StereoOdometry::predictMotion(double stamp)
{
  predicted_motion_ = constantVelocityMotion(stamp);
  prediction_ = has_velocity_ ? PredictionSource::ConstantVelocity : PredictionSource::None;
  prediction_reason_.clear();
  if (!has_last_frame_)
  {
    prediction_ = PredictionSource::None;
    prediction_reason_ = "first frame: no motion to predict";
    return;
  }
  if (!params_.imu.enabled)
  {
    prediction_reason_ = "imu/enabled is false";
    return;
  }
  const GyroRotation gyro = gyro_.rotationBetween(last_stamp_, stamp);
  if (!gyro.valid)
  {
    prediction_reason_ = gyro.reason;
    return;
  }
  // The gyro's rotation with the constant-velocity translation (the gyro says nothing about it).
  predicted_motion_.linear() = gyro.rotation.toRotationMatrix();
  prediction_ = PredictionSource::Imu;
  if (gyro_rejected_ > 0)
  {
    std::ostringstream note;
    note << "bridged " << gyro_rejected_ << " rejected gyro sample" << (gyro_rejected_ > 1 ? "s" : "")
         << " (last: " << gyro_last_rejection_ << ")";
    prediction_reason_ = note.str();
  }
}

void StereoOdometry::predictReference(std::vector<cv::Point2f>& predicted, Eigen::Isometry3d& cur_from_ref_prior) const
{
  const Eigen::Isometry3d world_from_cur = pose_ * predicted_motion_;
  cur_from_ref_prior = orthonormalized(world_from_cur.inverse() * reference_->pose);

  const std::vector<cv::KeyPoint>& left = reference_->features[0].keypoints;
  const std::vector<cv::KeyPoint>& right = reference_->features[1].keypoints;
  const cv::Size size = reference_->image[0].size();
  const double scale = appliedRightScale(right_scale_, params_.odometry.right_scale_deadband_px);
  const double offset = appliedDisparityOffset(disparity_offset_, params_.odometry);
  predicted.resize(reference_->stereo.size());
  for (std::size_t i = 0; i < reference_->stereo.size(); ++i)
  {
    const cv::Point2f& pl = left[reference_->stereo[i].left].pt;
    if (prediction_ == PredictionSource::None)
    {
      predicted[i] = pl;
      continue;
    }
    // Written out rather than scaleCorrected(): without a scale the arithmetic stays that of
    // before the scale existed (float difference first), bit for bit.
    const float pr = right[reference_->stereo[i].right].pt.x;
    const double disparity = pl.x - pr + offset + (scale == 0.0 ? 0.0 : scale * (pr - offset - camera_.cx) / camera_.cx);
    const Eigen::Vector3d point = cur_from_ref_prior * camera_.triangulate(pl.x, pl.y, disparity);
    predicted[i] = cv::Point2f(-1.0f, -1.0f);
    if (point.z() <= 0.0)
      continue;
    const Eigen::Vector2d uv = camera_.projectLeft(point);
    if (uv.x() >= 0.0 && uv.y() >= 0.0 && uv.x() < size.width && uv.y() < size.height)
      predicted[i] = cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
  }
}

void StereoOdometry::buildCorrespondences(const std::vector<QuadMatch>& quads)
{
  correspondences_.clear();
  reference_pixels_.clear();
  correspondence_keypoints_.clear();
  correspondence_right_.clear();
  correspondence_offset_ = appliedDisparityOffset(disparity_offset_, params_.odometry);
  correspondence_scale_ = appliedRightScale(right_scale_, params_.odometry.right_scale_deadband_px);
  const auto& left_ref = reference_->features[0].keypoints;
  const auto& right_ref = reference_->features[1].keypoints;
  const auto& left_cur = current_->features[0].keypoints;
  const auto& right_cur = current_->features[1].keypoints;
  const cv::Mat& anchor_image = current_->image[0];
  SubpixelRefiner refiner(params_.refinement);
  if (params_.refinement.enabled)
    measureBrightness(quads);
  const PatchCost ref_left_cost = params_.refinement.costFor(brightness_ratio_[0]);
  const PatchCost ref_right_cost = params_.refinement.costFor(brightness_ratio_[1]);
  const PatchCost cur_right_cost = params_.refinement.costFor(brightness_ratio_[2]);
  for (const QuadMatch& quad : quads)
  {
    // Every position is refined against the patch of the current left corner, so the four
    // observations are of one scene point (see subpixel_refinement.h).
    const cv::Point anchor = left_cur[quad.left_cur].pt;
    cv::Point2f pl_ref = left_ref[quad.left_ref].pt;
    cv::Point2f pr_ref = right_ref[quad.right_ref].pt;
    cv::Point2f pr_cur = right_cur[quad.right_cur].pt;
    if (params_.refinement.enabled && refiner.setAnchor(anchor_image, anchor))
    {
      refiner.refine(reference_->image[0], left_ref[quad.left_ref].pt, pl_ref, ref_left_cost);
      refiner.refine(reference_->image[1], right_ref[quad.right_ref].pt, pr_ref, ref_right_cost);
      refiner.refine(current_->image[1], right_cur[quad.right_cur].pt, pr_cur, cur_right_cost);
    }
    // Undo the disparity offset learnt so far as far as it is applied (OdometryParams::
    // disparity_offset_min_px), then the right-image scale as far as it is applied
    // (OdometryParams::right_scale_deadband_px).
    pr_ref.x -= static_cast<float>(correspondence_offset_);
    pr_cur.x -= static_cast<float>(correspondence_offset_);
    pr_ref.x = scaleCorrected(pr_ref.x, correspondence_scale_, camera_.cx);
    pr_cur.x = scaleCorrected(pr_cur.x, correspondence_scale_, camera_.cx);
    const double disparity = pl_ref.x - pr_ref.x;
    if (!(disparity > 0.0))
      continue;
    StereoCorrespondence c;
    c.point_ref = camera_.triangulate(pl_ref.x, 0.5 * (pl_ref.y + pr_ref.y), disparity);
    c.left = Eigen::Vector2d(anchor.x, anchor.y);
    c.right = Eigen::Vector2d(pr_cur.x, pr_cur.y);
    c.ref_left = Eigen::Vector2d(pl_ref.x, pl_ref.y);
    c.ref_right = Eigen::Vector2d(pr_ref.x, pr_ref.y);
    correspondences_.push_back(c);
    reference_pixels_.emplace_back(pl_ref.x, pl_ref.y);
    correspondence_keypoints_.emplace_back(quad.left_ref, quad.left_cur);
    correspondence_right_.emplace_back(quad.right_ref, quad.right_cur);
  }
}

void StereoOdometry::fail(FrameResult& result, TrackingStatus status, const std::string& reason,
                          const MotionEstimate* rotation_only)
{
  result.status = status;
  result.reason = reason;
  Eigen::Isometry3d motion = has_last_frame_ ? predicted_motion_ : Eigen::Isometry3d::Identity();
  Covariance6d lost = Covariance6d::Identity() * params_.odometry.failure_variance;
  if (rotation_only != nullptr)
  {
    // Its rotation measured, its translation the prediction's (from the reference): the
    // translation keeps the failure variance, the rotation takes its own.
    const Eigen::Isometry3d pose =
        orthonormalized(reference_->pose * orthonormalized(rotation_only->cur_from_ref).inverse());
    motion = orthonormalized(pose_.inverse() * pose);
    lost.bottomRightCorner<3, 3>() = rotation_only->covariance.bottomRightCorner<3, 3>();
  }
  result.motion_covariance = lost;
  result.pose_covariance = pose_covariance_ + lost;
  const double dt = result.stamp - last_stamp_;
  finish(result, orthonormalized(pose_ * motion), motion);
  if (rotation_only != nullptr && dt > 0.0)
  {
    // The next prediction turns at the measured rate; its translation is the old velocity's.
    last_motion_ = motion;
    last_motion_dt_ = dt;
  }
  if (static_cast<int>(current_->stereo.size()) >= params_.odometry.min_reference_stereo_matches)
  {
    makeReference(result);
  }
}

void StereoOdometry::finish(FrameResult& result, const Eigen::Isometry3d& pose, const Eigen::Isometry3d& motion)
{
  result.pose = pose;
  result.motion = motion;
  pose_ = pose;
  pose_covariance_ = result.pose_covariance;
  last_stamp_ = result.stamp;
  has_last_frame_ = true;
  last_frame_visual_ = result.status == TrackingStatus::FirstFrame;  // Ok sets it after finish()
  gyro_.discardBefore(result.stamp);
  gyro_rejected_ = 0;
  gyro_last_rejection_.clear();
  result.gyro_bias = gyro_.bias();
}

GyroSampleStatus StereoOdometry::addGyroSample(double stamp, const Eigen::Vector3d& rate)
{
  if (!params_.imu.enabled)
  {
    GyroSampleStatus ignored;
    ignored.reason = "imu/enabled is false: sample ignored";
    return ignored;
  }
  GyroSampleStatus status = gyro_.addSample(stamp, rate);
  if (!status.accepted)
  {
    ++gyro_rejected_;
    gyro_last_rejection_ = status.reason;
  }
  return status;
}

void StereoOdometry::setCameraFromImu(const Eigen::Quaterniond& camera_from_imu)
{
  gyro_.setCameraFromImu(camera_from_imu);
}

void StereoOdometry::measureBrightness(const std::vector<QuadMatch>& quads)
{
  // A patch this dark says little about a gain (and would divide by ~0) [grey levels].
  constexpr double kMinBrightness = 2.0;
  const int radius = params_.refinement.patch_radius_px;
  const cv::Mat* targets[3] = { &reference_->image[0], &reference_->image[1], &current_->image[1] };
  for (std::vector<double>& samples : brightness_samples_)
    samples.clear();
  for (const QuadMatch& quad : quads)
  {
    const double anchor = patchBrightness(current_->image[0], current_->features[0].keypoints[quad.left_cur].pt, radius);
    if (!(anchor >= kMinBrightness))
      continue;
    const cv::Point positions[3] = { reference_->features[0].keypoints[quad.left_ref].pt,
                                     reference_->features[1].keypoints[quad.right_ref].pt,
                                     current_->features[1].keypoints[quad.right_cur].pt };
    for (int k = 0; k < 3; ++k)
    {
      const double target = patchBrightness(*targets[k], positions[k], radius);
      if (target >= kMinBrightness)
        brightness_samples_[k].push_back(target / anchor);
    }
  }
  for (int k = 0; k < 3; ++k)
  {
    std::vector<double>& samples = brightness_samples_[k];
    if (samples.empty())
      continue;
    std::nth_element(samples.begin(), samples.begin() + samples.size() / 2, samples.end());
    brightness_ratio_[k] = samples[samples.size() / 2];
  }
}

void StereoOdometry::makeReference(FrameResult& result)
{
  std::swap(current_, reference_);
  reference_->pose = pose_;
  reference_->pose_covariance = pose_covariance_;
  has_reference_ = true;
  result.reference_changed = true;
  // A tracked keyframe entered the window in trackAndRefine(); any other new reference (the first
  // frame, a failed frame with good images) starts the window again: its pose is not measured.
  if (window_->enabled() && !result.ok())
    window_->restart(pose_);
}

bool StereoOdometry::refineAgainstTrackPatch(int track, const Frame& frame, int left_keypoint, int right_keypoint,
                                             double right_ratio, SubpixelRefiner& refiner,
                                             TrackObservation* observation) const
{
  cv::Mat patch = window_->patch(track);
  if (patch.empty())
    return false;
  const int radius = params_.refinement.patch_radius_px + 1;  // the refiner's bias fit needs one pixel more
  // The point looks larger where it is nearer than at the track's birth (window/scale_track_patches).
  // A ratio beyond 2 either way is the noise of a far point's small disparity, not a change of view
  // within a window: the patch is then compared as it is.
  const double birth_disparity = window_->patchDisparity(track);
  const double disparity = observation->left.x() - observation->right.x();
  if (params_.window.scale_track_patches && birth_disparity > 0.0 && disparity > 0.0)
  {
    const double scale = disparity / birth_disparity;
    if (scale > 0.5 && scale < 2.0)
      patch = scaledPatch(patch, scale);
  }
  // The patch's image and this one may differ in exposure (the frame's left image over the
  // patch's, and its right image over its left, right_ratio).
  const double gain = frame.exposure / window_->patchExposure(track);
  cv::Point2f left;
  cv::Point2f right;
  if (!refiner.setAnchor(patch, cv::Point(radius, radius)) ||
      !refiner.refine(frame.image[0], frame.features[0].keypoints[left_keypoint].pt, left,
                      params_.refinement.costFor(gain)) ||
      !refiner.refine(frame.image[1], frame.features[1].keypoints[right_keypoint].pt, right,
                      params_.refinement.costFor(gain * right_ratio)))
    return false;
  observation->left = Eigen::Vector2d(left.x, left.y);
  observation->right =
      Eigen::Vector2d(scaleCorrected(right.x - correspondence_offset_, correspondence_scale_, camera_.cx), right.y);
  return true;
}

std::vector<int> StereoOdometry::rejoinedTracks(const MotionEstimate& estimate, SubpixelRefiner& refiner)
{
  // Per correspondence: the candidate (rejoin_candidates_, its track set) it rejoins, -1 for none.
  std::vector<int> rejoined(correspondences_.size(), -1);
  if (!window_->enabled() || !(params_.window.rejoin_tracks_px > 0.0))
    return rejoined;
  rejoin_candidates_.clear();
  rejoin_inliers_.clear();
  for (int i : estimate.inliers)
  {
    if (reference_->track_id[correspondence_keypoints_[i].first] >= 0)
      continue;
    rejoin_candidates_.push_back(TrackObservation{ -1, correspondences_[i].ref_left, correspondences_[i].ref_right });
    rejoin_inliers_.push_back(i);
  }
  const std::vector<int> tracks = window_->rejoinTracks(camera_, rejoin_candidates_);
  const bool anchored = params_.window.anchor_tracks && params_.refinement.enabled;
  for (std::size_t k = 0; k < tracks.size(); ++k)
  {
    if (tracks[k] < 0)
      continue;
    const int i = rejoin_inliers_[k];
    TrackObservation& observation = rejoin_candidates_[k];
    observation.track = tracks[k];
    if (anchored)
    {
      // The track's own patch must find the reference corner where the frame pair's refinement
      // found it: a different scene point that happens to lie near the projection does not.
      const Eigen::Vector2d left = observation.left;
      const Eigen::Vector2d right = observation.right;
      const double max_shift = params_.window.rejoin_max_shift_px;
      if (!refineAgainstTrackPatch(tracks[k], *reference_, correspondence_keypoints_[i].first,
                                   correspondence_right_[i].first, brightness_ratio_[1] / brightness_ratio_[0],
                                   refiner, &observation) ||
          (observation.left - left).cwiseAbs().maxCoeff() > max_shift ||
          std::abs(observation.right.x() - right.x()) > max_shift ||
          std::abs(observation.right.y() - right.y()) > max_shift)
        continue;
    }
    rejoined[i] = static_cast<int>(k);
  }
  return rejoined;
}

void StereoOdometry::trackAndRefine(const MotionEstimate& estimate, bool keyframe, Eigen::Isometry3d* pose,
                                    FrameResult& result)
{
  const Clock::time_point start = Clock::now();
  const bool windowed = window_->enabled();
  const bool anchored = windowed && params_.window.anchor_tracks && params_.refinement.enabled;
  const int radius = params_.refinement.patch_radius_px + 1;  // the refiner's bias fit needs one pixel more
  const cv::Rect image_rect(0, 0, current_->image[0].cols, current_->image[0].rows);
  SubpixelRefiner refiner(params_.refinement);
  track_ages_.clear();
  window_observations_.clear();
  const std::vector<int> rejoined = rejoinedTracks(estimate, refiner);
  for (int i : estimate.inliers)
  {
    const StereoCorrespondence& c = correspondences_[i];
    const int ref_keypoint = correspondence_keypoints_[i].first;
    const int cur_keypoint = correspondence_keypoints_[i].second;
    const cv::Point anchor = current_->features[0].keypoints[cur_keypoint].pt;
    int& id = reference_->track_id[ref_keypoint];
    if (id < 0 && rejoined[i] >= 0)
    {
      // The reference keyframe observes a window track again (window/rejoin_tracks_px): the track
      // goes on, with its patch; its age counts the keyframes that saw it.
      const TrackObservation& observation = rejoin_candidates_[rejoined[i]];
      id = observation.track;
      Eigen::Vector3d point;
      int keyframes = 0;
      window_->refinedPoint(id, &point, &keyframes);
      reference_->track_age[ref_keypoint] = keyframes + 1;
      window_->observeNewest(observation);
      ++result.rejoined_tracks;
    }
    const bool born = id < 0;
    if (born)
    {
      // A track is born in the reference frame, the keyframe it was first matched from; its four
      // observations of this pair are refined against the current left patch, which becomes its
      // appearance.
      id = next_track_id_++;
      reference_->track_age[ref_keypoint] = 1;
      if (windowed)
        window_->observeNewest(TrackObservation{ id, c.ref_left, c.ref_right });
      const cv::Rect patch(anchor.x - radius, anchor.y - radius, 2 * radius + 1, 2 * radius + 1);
      if (anchored && (patch & image_rect) == patch)
        window_->setPatch(id, current_->image[0](patch), current_->exposure, c.left.x() - c.right.x());
    }
    current_->track_id[cur_keypoint] = id;
    current_->track_age[cur_keypoint] = reference_->track_age[ref_keypoint] + 1;
    track_ages_.push_back(current_->track_age[cur_keypoint]);
    if (!windowed || !keyframe)
      continue;
    TrackObservation observation{ id, c.left, c.right };
    if (!born && anchored)
      refineAgainstTrackPatch(id, *current_, cur_keypoint, correspondence_right_[i].second, brightness_ratio_[2],
                              refiner, &observation);
    window_observations_.push_back(observation);
  }
  if (!track_ages_.empty())
  {
    long long sum = 0;
    for (int age : track_ages_)
      sum += age;
    result.track_age_mean = static_cast<double>(sum) / track_ages_.size();
    std::nth_element(track_ages_.begin(), track_ages_.begin() + track_ages_.size() / 2, track_ages_.end());
    result.track_age_median = track_ages_[track_ages_.size() / 2];
  }
  result.window_status = !windowed ? WindowStatus::Off : keyframe ? WindowStatus::Refined : WindowStatus::NotKeyframe;
  if (windowed && keyframe)
  {
    window_->addKeyframe(*pose, window_observations_);
    const WindowSolution solution = window_->refine(camera_);
    result.window_status = solution.status;
    result.window_reason = solution.reason;
    result.window_keyframes = window_->keyframes();
    result.window_points = static_cast<int>(solution.points.size());
    result.window_iterations = solution.iterations;
    result.window_rejected_tracks = solution.rejected_tracks;
    result.window_rejected_observations = solution.rejected_observations;
    if (solution.status == WindowStatus::Refined)
    {
      *pose = orthonormalized(solution.poses.back());
      if (solution.has_covariance)
      {
        // The window's motion since the previous keyframe (the reference) replaces the two-frame one.
        const Covariance6d ad = adjoint(pose->inverse() * reference_->pose);
        result.motion_covariance = solution.motion_covariance;
        result.pose_covariance = ad * reference_->pose_covariance * ad.transpose() + solution.motion_covariance;
      }
    }
  }
  result.times.window_ms = millisecondsSince(start);
}

}  // namespace msd_vo
