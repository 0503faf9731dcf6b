#include "msd_vo/ros/stereo_odometry_ros.h"

#include "msd_vo/core/parameters.h"
#include "msd_vo/ros/conversions.h"

#include <cv_bridge/cv_bridge.h>
#include <nav_msgs/Path.h>
#include <tf2_eigen/tf2_eigen.h>

#include <boost/make_shared.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{

namespace
{

using Clock = std::chrono::steady_clock;

constexpr double kThrottle = 5.0;  // [s] between repeated per-frame messages
// IMU messages queued between two stereo sets at most (5 s at 200 Hz): beyond, the oldest go.
constexpr std::size_t kMaxQueuedImu = 1000;
// A step between stamps this many times the previous one, and at least kForwardJumpMinS, is a jump
// forward (a paused camera, a /clock jump): tracked as one step, with a warning.
constexpr double kForwardJumpSteps = 10.0;
constexpr double kForwardJumpMinS = 1.0;
// An image input that has a publisher but has delivered nothing yet is checked every
// kInputRecheckPeriod [s] and subscribed again once it stayed so, with the same publishers, for
// kSilentChecks checks in a row (StereoOdometryRos::recheckInputs). Long enough that a publisher
// which starts right after connecting (a driver, a bag, the tests) is never cut off in its first
// message.
constexpr double kInputRecheckPeriod = 2.0;
constexpr int kSilentChecks = 3;

double millisecondsSince(Clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// The health monitor's clock: monotonic wall time, so that a camera that stops goes stale even
/// when /clock (a bag) stops with it.
double healthClock()
{
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

// The dynamic_reconfigure tunables, one line each way, so the list cannot diverge between reading
// and writing.
void toConfig(const StereoOdometryParams& p, bool publish_tf, StereoOdometryConfig& c)
{
  c.fast_threshold = p.detector.fast_threshold;
  c.max_corners_per_cell = p.detector.max_corners_per_cell;
  c.ratio = p.matcher.ratio;
  c.kdtree_checks = p.matcher.kdtree_checks;
  c.max_per_bucket = p.bucketing.max_per_bucket;
  c.inlier_threshold_px = p.estimator.inlier_threshold_px;
  c.ransac_iterations = p.estimator.ransac_iterations;
  c.reference_min_flow_px = p.odometry.reference_min_flow_px;
  c.publish_tf = publish_tf;
}

void fromConfig(const StereoOdometryConfig& c, StereoOdometryParams& p)
{
  p.detector.fast_threshold = c.fast_threshold;
  p.detector.max_corners_per_cell = c.max_corners_per_cell;
  p.matcher.ratio = c.ratio;
  p.matcher.kdtree_checks = c.kdtree_checks;
  p.bucketing.max_per_bucket = c.max_per_bucket;
  p.estimator.inlier_threshold_px = c.inlier_threshold_px;
  p.estimator.ransac_iterations = c.ransac_iterations;
  p.odometry.reference_min_flow_px = c.reference_min_flow_px;
}

/// "section/name old -> new" for each parameter that differs (formatParameters() lists the same
/// parameters in the same order, a section line and then one "  name: value" line per parameter).
std::string changedParameters(const StereoOdometryParams& before, const StereoOdometryParams& after)
{
  std::istringstream old_lines(formatParameters(before));
  std::istringstream new_lines(formatParameters(after));
  std::string old_line;
  std::string new_line;
  std::string section;
  std::string changes;
  while (std::getline(old_lines, old_line) && std::getline(new_lines, new_line))
  {
    if (!old_line.empty() && old_line[0] != ' ')
      section = old_line.substr(0, old_line.find(':'));
    else if (old_line != new_line)
    {
      const std::size_t colon = old_line.find(':');
      const std::size_t name_start = old_line.find_first_not_of(' ');
      changes += (changes.empty() ? "" : ", ") + section + "/" + old_line.substr(name_start, colon - name_start) +
                 old_line.substr(colon + 1) + " ->" + new_line.substr(new_line.find(':') + 1);
    }
  }
  return changes;
}

/// The kind of an IMU problem for throttling: its text up to the first number.
std::string problemKind(const std::string& text)
{
  return text.substr(0, text.find_first_of("0123456789+-("));
}

bool sameCamera(const StereoCamera& a, const StereoCamera& b)
{
  return a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy && a.baseline == b.baseline;
}

}  // namespace

StereoOdometryRos::StereoOdometryRos(const ros::NodeHandle& nh, const ros::NodeHandle& private_nh,
                                     const std::string& name)
  : nh_(nh)
  , private_nh_(private_nh)
  , name_(name)
  , it_(nh_)
  , image_hints_("raw", ros::TransportHints(), private_nh_)
  , private_it_(private_nh_)
{
  const ParameterReport report = loadParameters(private_nh_, params_, ros_params_);
  for (const std::string& warning : report.warnings)
    ROS_WARN_NAMED(name_, "%s", warning.c_str());
  if (!report.errors.empty())
  {
    // A node that guesses around a bad configuration produces odometry nobody asked for.
    std::ostringstream why;
    why << "invalid configuration, the stereo odometry does not start:";
    for (const std::string& error : report.errors)
      why << "\n  - " << error;
    why << "\nFix these parameters (the YAML file given to the launch file's 'config' argument, or the parameter "
           "server) and restart.";
    throw std::runtime_error(why.str());
  }
  ROS_INFO_NAMED(name_, "effective configuration of %s:\n%s%s", private_nh_.getNamespace().c_str(),
                 formatParameters(ros_params_).c_str(), formatParameters(params_).c_str());
  health_ = OdometryHealth(ros_params_.diagnostics);

  tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh_);

  odometry_pub_ = private_nh_.advertise<nav_msgs::Odometry>("odometry", 10);
  pose_pub_ = private_nh_.advertise<geometry_msgs::PoseStamped>("pose", 10);
  path_pub_ = private_nh_.advertise<nav_msgs::Path>("path", 1);
  info_pub_ = private_nh_.advertise<OdometryInfo>("info", 10);
  cloud_pub_ = private_nh_.advertise<sensor_msgs::PointCloud2>("point_cloud", 1);
  features_pub_ = private_it_.advertise("features_image", 1);
  reset_service_ = private_nh_.advertiseService("reset_pose", &StereoOdometryRos::resetPose, this);
  set_pose_service_ = private_nh_.advertiseService("set_pose", &StereoOdometryRos::setPose, this);

  // dynamic_reconfigure's server starts from its .cfg defaults (or stale values on the parameter
  // server) and would hand them to the callback; seeding it with the loaded parameters before
  // the callback is set keeps the YAML values in force.
  reconfigure_server_ = std::make_unique<dynamic_reconfigure::Server<Config>>(reconfigure_mutex_, private_nh_);
  Config initial;
  reconfigure_server_->getConfigDefault(initial);
  toConfig(params_, ros_params_.publish_tf, initial);
  reconfigure_server_->updateConfig(initial);
  reconfigure_server_->setCallback([this](Config& config, uint32_t level) { reconfigure(config, level); });

  // /diagnostics, before subscribing (the callbacks feed it). The set rate is diagnostic_updater's
  // own FrequencyStatus (ROS time: a bag played faster still shows the camera's rate); tracking and
  // processing time come from health_.
  min_rate_ = ros_params_.diagnostics.min_rate;
  max_rate_ = ros_params_.diagnostics.max_rate;
  diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh_, private_nh_, name_);
  diagnostics_->setHardwareID(nh_.resolveName("left/image_rect"));
  rate_status_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
      diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.1, 5), "stereo set rate");
  diagnostics_->add(*rate_status_);
  diagnostics_->add("processing time", this, &StereoOdometryRos::diagnoseProcessingTime);
  diagnostics_->add("tracking", this, &StereoOdometryRos::diagnoseTracking);
  diagnostics_timer_ = nh_.createWallTimer(ros::WallDuration(ros_params_.diagnostics.period),
                                           &StereoOdometryRos::publishDiagnostics, this);

  const int queue = ros_params_.queue_size;
  if (params_.imu.enabled)
  {
    // Before the images: samples that precede the first frames are already there.
    imu_sub_ = private_nh_.subscribe("imu", 500, &StereoOdometryRos::imuCallback, this);
    ROS_INFO_NAMED(name_,
                   "IMU-aided motion prediction on (imu/enabled): gyro from %s, its frame's rotation from tf (%s <- "
                   "the IMU's header.frame_id)",
                   imu_sub_.getTopic().c_str(), ros_params_.base_frame_id.c_str());
  }
  left_sub_.subscribe(it_, "left/image_rect", queue, image_hints_);
  right_sub_.subscribe(it_, "right/image_rect", queue, image_hints_);
  left_info_sub_.subscribe(nh_, "left/camera_info", queue);
  right_info_sub_.subscribe(nh_, "right/camera_info", queue);
  left_sub_.registerCallback([this](const sensor_msgs::ImageConstPtr&) {
    ++left_count_;
    left_delivered_ = true;
  });
  right_sub_.registerCallback([this](const sensor_msgs::ImageConstPtr&) {
    ++right_count_;
    right_delivered_ = true;
  });
  left_info_sub_.registerCallback([this](const sensor_msgs::CameraInfoConstPtr&) { ++left_info_count_; });
  right_info_sub_.registerCallback([this](const sensor_msgs::CameraInfoConstPtr&) { ++right_info_count_; });
  if (ros_params_.approximate_sync)
  {
    approximate_sync_ = std::make_unique<ApproximateSync>(ApproximatePolicy(queue), left_sub_, left_info_sub_,
                                                          right_sub_, right_info_sub_);
    approximate_sync_->registerCallback(&StereoOdometryRos::stereoCallback, this);
  }
  else
  {
    exact_sync_ =
        std::make_unique<ExactSync>(ExactPolicy(queue), left_sub_, left_info_sub_, right_sub_, right_info_sub_);
    exact_sync_->registerCallback(&StereoOdometryRos::stereoCallback, this);
    exact_sync_->registerDropCallback(&StereoOdometryRos::countDropped, this);
  }
  sync_timer_ =
      nh_.createWallTimer(ros::WallDuration(ros_params_.sync_check_period), &StereoOdometryRos::checkSync, this);
  input_recheck_timer_ =
      nh_.createWallTimer(ros::WallDuration(kInputRecheckPeriod), &StereoOdometryRos::recheckInputs, this);


  ROS_INFO_NAMED(name_, "waiting for %s synchronised stereo sets on %s, %s, %s, %s",
                 ros_params_.approximate_sync ? "approximately" : "exactly", left_sub_.getTopic().c_str(),
                 left_info_sub_.getTopic().c_str(), right_sub_.getTopic().c_str(), right_info_sub_.getTopic().c_str());
}

StereoOdometryRos::~StereoOdometryRos()
{
  // Stop the inputs first: a callback running on another thread must not see half-destroyed members.
  sync_timer_.stop();
  input_recheck_timer_.stop();
  diagnostics_timer_.stop();
  left_sub_.unsubscribe();
  right_sub_.unsubscribe();
  left_info_sub_.unsubscribe();
  right_info_sub_.unsubscribe();
  imu_sub_.shutdown();
  reset_service_.shutdown();
  set_pose_service_.shutdown();
}

void StereoOdometryRos::stereoCallback(const sensor_msgs::ImageConstPtr& left,
                                       const sensor_msgs::CameraInfoConstPtr& left_info,
                                       const sensor_msgs::ImageConstPtr& right,
                                       const sensor_msgs::CameraInfoConstPtr& right_info)
{
  const Clock::time_point started = Clock::now();
  ++synced_count_;
  rate_status_->tick();
  std::lock_guard<std::mutex> lock(mutex_);

  std_msgs::Header info_header;
  info_header.stamp = left->header.stamp;
  info_header.frame_id = ros_params_.odom_frame_id;

  StereoCamera camera;
  std::string bad = stereoCameraFromInfo(*left_info, *right_info, camera);
  if (!bad.empty())
  {
    ROS_ERROR_THROTTLE_NAMED(kThrottle, name_, "%s (on %s / %s); no odometry until the calibration is fixed",
                             bad.c_str(), left_info_sub_.getTopic().c_str(), right_info_sub_.getTopic().c_str());
    publishRejected(info_header, bad);
    return;
  }
  // D and R are not used, but a broken one says that the calibration cannot be trusted.
  bad = checkRawCalibration(*left_info);
  std::string info_side = "left camera_info on " + left_info_sub_.getTopic();
  if (bad.empty())
  {
    bad = checkRawCalibration(*right_info);
    info_side = "right camera_info on " + right_info_sub_.getTopic();
  }
  if (!bad.empty())
  {
    bad = info_side + ": " + bad;
    ROS_ERROR_THROTTLE_NAMED(kThrottle, name_, "%s; no odometry until the calibration is fixed", bad.c_str());
    publishRejected(info_header, bad);
    return;
  }
  // Rectified by image_proc, the images come with the raw camera's camera_info: its D is that of
  // the raw image and expected. Otherwise a D means that the images may well be raw ones.
  if (!distortion_warned_ && !ros_params_.images_rectified_upstream &&
      (hasDistortion(*left_info) || hasDistortion(*right_info)))
  {
    distortion_warned_ = true;
    ROS_WARN_NAMED(name_,
                   "%s or %s has non-zero distortion coefficients D: msd_vo needs rectified images (e.g. "
                   "image_proc's image_rect: stereo_odometry.launch rectify:=true) and ignores D. If the images "
                   "are rectified by image_proc or stereo_image_proc (whose camera_info keeps the raw camera's D), "
                   "set ~images_rectified_upstream to true; if they are rectified otherwise, set D to zeros.",
                   left_info_sub_.getTopic().c_str(), right_info_sub_.getTopic().c_str());
  }

  cv_bridge::CvImageConstPtr left_grey;
  cv_bridge::CvImageConstPtr right_grey;
  bad = toMono8(left, ros_params_.mono16_max, left_grey);
  std::string topic = left_sub_.getTopic();
  if (bad.empty())
  {
    bad = toMono8(right, ros_params_.mono16_max, right_grey);
    topic = right_sub_.getTopic();
  }
  if (!bad.empty())
  {
    ROS_ERROR_THROTTLE_NAMED(kThrottle, name_, "%s: %s; frame skipped", topic.c_str(), bad.c_str());
    publishRejected(info_header, topic + ": " + bad);
    return;
  }
  if (left_grey->image.size() != right_grey->image.size())
  {
    std::ostringstream why;
    why << "left and right images differ in size (" << left->width << "x" << left->height << " on "
        << left_sub_.getTopic() << ", " << right->width << "x" << right->height << " on " << right_sub_.getTopic()
        << "); publish a rectified pair of equal size";
    ROS_ERROR_THROTTLE_NAMED(kThrottle, name_, "%s; frame skipped", why.str().c_str());
    publishRejected(info_header, why.str());
    return;
  }
  // P describes the image it was calibrated for; applied to an image of another size (binned,
  // cropped, or the wrong camera_info) it gives a wrong scale and direction of every motion.
  bad = checkInfoSize(*left_info, *left, "left");
  if (bad.empty())
    bad = checkInfoSize(*right_info, *right, "right");
  if (!bad.empty())
  {
    ROS_ERROR_THROTTLE_NAMED(kThrottle, name_, "%s (on %s / %s); frame skipped", bad.c_str(),
                             left_info_sub_.getTopic().c_str(), right_info_sub_.getTopic().c_str());
    publishRejected(info_header, bad);
    return;
  }

  const ros::Time stamp = left->header.stamp;
  if (stamp.isZero())
  {
    // Zero means "not set" in ROS; taken as a time it would look like time going backwards and reset.
    const std::string why = "the stamp of the images is 0 (not set by the driver or the bag's writer)";
    ROS_ERROR_THROTTLE_NAMED(kThrottle, name_, "%s on %s; frame skipped", why.c_str(), left_sub_.getTopic().c_str());
    publishRejected(info_header, why);
    return;
  }
  if (has_last_stamp_ && stamp < last_stamp_)
  {
    ROS_WARN_NAMED(name_,
                   "time went backwards on %s (%.3f s -> %.3f s): odometry reset to the identity, path cleared "
                   "(a looping bag or a /clock jump?)",
                   left_sub_.getTopic().c_str(), last_stamp_.toSec(), stamp.toSec());
    if (odometry_)
      odometry_->reset();
    pending_pose_cam_ = Eigen::Isometry3d::Identity();
    clearPath();
    has_last_output_ = false;
  }

  const double step = has_last_stamp_ && stamp > last_stamp_ ? (stamp - last_stamp_).toSec() : 0.0;
  if (last_step_s_ > 0.0 && step > std::max(kForwardJumpMinS, kForwardJumpSteps * last_step_s_))
  {
    ROS_WARN_NAMED(name_,
                   "stamps jumped forward by %.3f s on %s (%.3f s -> %.3f s; the sets before were %.3f s apart): "
                   "tracked as one step (a paused camera or a /clock jump?)",
                   step, left_sub_.getTopic().c_str(), last_stamp_.toSec(), stamp.toSec(), last_step_s_);
  }

  if (!odometry_)
  {
    odometry_ = std::make_unique<StereoOdometry>(camera, params_);  // both validated: does not throw
    odometry_->setPose(pending_pose_cam_);
    ROS_INFO_NAMED(name_, "calibration from %s: fx %.3f fy %.3f cx %.3f cy %.3f px, baseline %.4f m",
                   right_info_sub_.getTopic().c_str(), camera.fx, camera.fy, camera.cx, camera.cy, camera.baseline);
  }
  else if (!sameCamera(camera, odometry_->camera()))
  {
    ROS_WARN_NAMED(name_,
                   "calibration changed (fx %.3f fy %.3f cx %.3f cy %.3f px, baseline %.4f m): tracking restarts "
                   "from the current pose",
                   camera.fx, camera.fy, camera.cx, camera.cy, camera.baseline);
    odometry_->setCamera(camera);
  }
  lookupCameraTransform(left->header.frame_id);
  if (params_.imu.enabled)
    feedImu();

  const FrameResult result = odometry_->process(left_grey->image, right_grey->image, stamp.toSec());
  if (result.status == TrackingStatus::InvalidInput)
  {
    ROS_WARN_THROTTLE_NAMED(kThrottle, name_, "frame at %.3f s rejected: %s", stamp.toSec(), result.reason.c_str());
    publishRejected(info_header, result.reason);
    return;
  }
  has_last_stamp_ = true;
  last_stamp_ = stamp;
  last_step_s_ = step;
  if (result.status == TrackingStatus::FirstFrame && !result.reason.empty())
  {
    // The core restarted on its own (it saw a stamp the wrapper did not flag).
    ROS_WARN_NAMED(name_, "%s: odometry reset (looping bag?), path cleared", result.reason.c_str());
    clearPath();
    has_last_output_ = false;
  }
  else if (result.status == TrackingStatus::UnverifiableMotion)
  {
    // The reason says whether the rotation was measured (and the translation predicted).
    ROS_WARN_THROTTLE_NAMED(kThrottle, name_,
                            "motion not verifiable at %.3f s (%s); published with a large covariance on what "
                            "was not measured",
                            stamp.toSec(), result.reason.c_str());
  }
  else if (!result.ok() && result.status != TrackingStatus::FirstFrame)
  {
    ROS_WARN_THROTTLE_NAMED(kThrottle, name_,
                            "tracking failed at %.3f s (%s: %s); publishing the %s prediction "
                            "with a large covariance",
                            stamp.toSec(), toString(result.status), result.reason.c_str(),
                            result.prediction == PredictionSource::Imu ? "gyro + constant-velocity"
                                                                       : "constant-velocity");
  }
  if (params_.imu.enabled && result.status != TrackingStatus::FirstFrame &&
      result.prediction != PredictionSource::Imu && imuWarningDue("fallback: " + problemKind(result.prediction_reason)))
  {
    ROS_WARN_NAMED(name_, "no gyro prediction at %.3f s (%s): constant velocity instead. Gyro topic: %s",
                   stamp.toSec(), result.prediction_reason.c_str(), imu_sub_.getTopic().c_str());
  }
  publishResult(result, left, left_grey->image,
                std::chrono::duration<double, std::milli>(Clock::now() - started).count() - result.times.total_ms);
}

void StereoOdometryRos::imuCallback(const sensor_msgs::ImuConstPtr& msg)
{
  std::lock_guard<std::mutex> lock(imu_mutex_);
  imu_queue_.push_back({ msg->header.stamp.toSec(),
                         Eigen::Vector3d(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z),
                         msg->header.frame_id });
  if (imu_queue_.size() > kMaxQueuedImu)
  {
    imu_queue_.pop_front();
    ++imu_overflow_;
  }
}

bool StereoOdometryRos::imuWarningDue(const std::string& kind)
{
  // Throttled per kind of problem, not per call site: a NaN stream must not hide a clock that
  // went backwards a second later.
  const double now = healthClock();
  if (imu_warned_.size() > 100)
    imu_warned_.clear();
  auto it = imu_warned_.find(kind);
  if (it != imu_warned_.end() && now - it->second < kThrottle)
    return false;
  imu_warned_[kind] = now;
  return true;
}

std::string StereoOdometryRos::cameraFromImu(const std::string& imu_frame, Eigen::Quaterniond& camera_from_imu)
{
  if (!has_base_cam_)
    return "the camera's pose in " + ros_params_.base_frame_id + " is not known (see the warning about " +
           ros_params_.base_frame_id + " <- camera), so neither is the IMU's rotation into the camera frame";
  if (imu_frame.empty())
    return "the IMU messages have an empty header.frame_id: their rotation into the camera frame is unknown";
  auto found = base_from_imu_.find(imu_frame);
  if (found == base_from_imu_.end())
  {
    Eigen::Quaterniond base_from_imu = Eigen::Quaterniond::Identity();
    if (imu_frame != ros_params_.base_frame_id)
    {
      // Like the camera's: only the first attempt per frame waits; the transform is taken as static.
      if (imu_tf_attempted_.size() > 100)
        imu_tf_attempted_.clear();  // a stream of ever new frame names must not grow it
      const bool first = !imu_tf_attempted_[imu_frame];
      imu_tf_attempted_[imu_frame] = true;
      try
      {
        const geometry_msgs::TransformStamped t = tf_buffer_->lookupTransform(
            ros_params_.base_frame_id, imu_frame, ros::Time(0), ros::Duration(first ? ros_params_.tf_timeout : 0.0));
        base_from_imu = Eigen::Quaterniond(t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y,
                                           t.transform.rotation.z);
      }
      catch (const tf2::TransformException& e)
      {
        return "no transform " + ros_params_.base_frame_id + " <- " + imu_frame + " in tf (" + e.what() +
               "); publish the IMU mounting, e.g. with a static_transform_publisher";
      }
      if (!base_from_imu.coeffs().allFinite() || base_from_imu.norm() < 1e-6)
        return "the transform " + ros_params_.base_frame_id + " <- " + imu_frame + " in tf has no valid rotation";
    }
    found = base_from_imu_.emplace(imu_frame, base_from_imu.normalized()).first;
    const Eigen::Quaterniond q = found->second;
    ROS_INFO_NAMED(name_, "IMU frame %s in %s: quaternion (x %.4f, y %.4f, z %.4f, w %.4f)", imu_frame.c_str(),
                   ros_params_.base_frame_id.c_str(), q.x(), q.y(), q.z(), q.w());
  }
  camera_from_imu = (Eigen::Quaterniond(T_base_cam_.linear()).conjugate() * found->second).normalized();
  return "";
}

void StereoOdometryRos::feedImu()
{
  std::deque<QueuedImu> queued;
  std::size_t overflow = 0;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    queued.swap(imu_queue_);
    std::swap(overflow, imu_overflow_);
  }
  if (overflow > 0 && imuWarningDue("overflow"))
  {
    ROS_WARN_NAMED(name_, "%s: %zu IMU messages dropped between two stereo sets (more than %zu)",
                   imu_sub_.getTopic().c_str(), overflow, kMaxQueuedImu);
  }
  for (const QueuedImu& sample : queued)
  {
    Eigen::Quaterniond camera_from_imu;
    const std::string unknown = cameraFromImu(sample.frame_id, camera_from_imu);
    if (!unknown.empty())
    {
      if (imuWarningDue("frame " + sample.frame_id))
      {
        ROS_WARN_NAMED(name_, "%s: IMU samples in frame '%s' rejected: %s", imu_sub_.getTopic().c_str(),
                       sample.frame_id.c_str(), unknown.c_str());
      }
      continue;
    }
    if (!has_camera_from_imu_ || !camera_from_imu.isApprox(camera_from_imu_, 1e-12))
    {
      camera_from_imu_ = camera_from_imu;
      has_camera_from_imu_ = true;
      odometry_->setCameraFromImu(camera_from_imu_);
    }
    const GyroSampleStatus status = odometry_->addGyroSample(sample.stamp, sample.rate);
    if (!status.reason.empty() && imuWarningDue(problemKind(status.reason)))
    {
      ROS_WARN_NAMED(name_, "%s: IMU sample at %.3f s %s: %s", imu_sub_.getTopic().c_str(), sample.stamp,
                     status.accepted ? "accepted" : "rejected", status.reason.c_str());
    }
  }
}

void StereoOdometryRos::lookupCameraTransform(const std::string& camera_frame)
{
  if (camera_frame != camera_frame_)
  {
    camera_frame_ = camera_frame;
    has_base_cam_ = false;
    tf_attempted_ = false;
  }
  if (has_base_cam_)
    return;
  if (camera_frame.empty())
  {
    ROS_WARN_THROTTLE_NAMED(10.0, name_,
                            "the images on %s have an empty header.frame_id: cannot look up %s <- camera in tf; "
                            "using identity (camera at %s, optical axes)",
                            left_sub_.getTopic().c_str(), ros_params_.base_frame_id.c_str(),
                            ros_params_.base_frame_id.c_str());
    identity_warned_ = true;
    return;
  }
  if (camera_frame == ros_params_.base_frame_id)
  {
    T_base_cam_.setIdentity();
    has_base_cam_ = true;
    return;
  }
  // Only the first attempt waits (the static transform may not have arrived yet); later ones must
  // not stall every frame.
  const ros::Duration timeout(tf_attempted_ ? 0.0 : ros_params_.tf_timeout);
  tf_attempted_ = true;
  try
  {
    const geometry_msgs::TransformStamped t =
        tf_buffer_->lookupTransform(ros_params_.base_frame_id, camera_frame, ros::Time(0), timeout);
    T_base_cam_ = tf2::transformToEigen(t);
    T_base_cam_.linear() = Eigen::Quaterniond(T_base_cam_.linear()).normalized().toRotationMatrix();
    has_base_cam_ = true;
    const Eigen::Vector3d p = T_base_cam_.translation();
    const Eigen::Quaterniond q(T_base_cam_.linear());
    if (identity_warned_)
    {
      ROS_WARN_NAMED(name_,
                     "%s <- %s arrived in tf after frames were published with identity; using it from now on "
                     "(the published pose jumps once)",
                     ros_params_.base_frame_id.c_str(), camera_frame.c_str());
    }
    ROS_INFO_NAMED(
        name_, "camera %s in %s: translation (%.3f, %.3f, %.3f) m, quaternion (x %.4f, y %.4f, z %.4f, w %.4f)",
        camera_frame.c_str(), ros_params_.base_frame_id.c_str(), p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
  }
  catch (const tf2::TransformException& e)
  {
    identity_warned_ = true;
    ROS_WARN_THROTTLE_NAMED(10.0, name_,
                            "no transform %s <- %s in tf (%s); using identity, i.e. the odometry of the camera's "
                            "optical frame (z forward). Publish the camera mounting, e.g. with robot_state_publisher "
                            "or a static_transform_publisher.",
                            ros_params_.base_frame_id.c_str(), camera_frame.c_str(), e.what());
  }
}

void StereoOdometryRos::publishRejected(const std_msgs::Header& header, const std::string& reason)
{
  FrameResult rejected;
  rejected.status = TrackingStatus::InvalidInput;
  rejected.reason = reason;
  info_pub_.publish(boost::make_shared<OdometryInfo>(makeInfoMsg(rejected, header, 0.0, 0.0)));
  health_.recordRejected(healthClock(), reason);
}

void StereoOdometryRos::publishResult(const FrameResult& result, const sensor_msgs::ImageConstPtr& left,
                                      const cv::Mat& left_grey, double wrapper_ms_so_far)
{
  const Clock::time_point started = Clock::now();
  const ros::Time stamp = left->header.stamp;
  std_msgs::Header header;
  header.stamp = stamp;
  header.frame_id = ros_params_.odom_frame_id;

  double dt = 0.0;
  if (result.status != TrackingStatus::FirstFrame && has_last_output_)
    dt = (stamp - last_output_stamp_).toSec();
  auto odometry = boost::make_shared<nav_msgs::Odometry>(
      makeOdometryMsg(result, T_base_cam_, dt, header, ros_params_.base_frame_id, params_.odometry.failure_variance));
  has_last_output_ = true;
  last_output_stamp_ = stamp;

  auto pose = boost::make_shared<geometry_msgs::PoseStamped>();
  pose->header = header;
  pose->pose = odometry->pose.pose;

  path_.push_back(*pose);
  if (ros_params_.path_max_length > 0)
  {
    while (path_.size() > static_cast<std::size_t>(ros_params_.path_max_length))
      path_.pop_front();
  }

  if (ros_params_.publish_tf)
  {
    geometry_msgs::TransformStamped transform;
    transform.header.stamp = stamp;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    tf2::fromMsg(odometry->pose.pose, T);
    if (ros_params_.invert_tf)
    {
      transform = tf2::eigenToTransform(T.inverse());
      transform.header.frame_id = ros_params_.base_frame_id;
      transform.child_frame_id = ros_params_.odom_frame_id;
    }
    else
    {
      transform = tf2::eigenToTransform(T);
      transform.header.frame_id = ros_params_.odom_frame_id;
      transform.child_frame_id = ros_params_.base_frame_id;
    }
    transform.header.stamp = stamp;
    tf_broadcaster_.sendTransform(transform);
  }

  odometry_pub_.publish(odometry);
  pose_pub_.publish(pose);
  if (path_pub_.getNumSubscribers() > 0)
  {
    auto path = boost::make_shared<nav_msgs::Path>();
    path->header = header;
    path->poses.assign(path_.begin(), path_.end());
    path_pub_.publish(path);
  }
  if (cloud_pub_.getNumSubscribers() > 0)
  {
    std_msgs::Header camera_header = left->header;
    cloud_pub_.publish(
        boost::make_shared<sensor_msgs::PointCloud2>(makePointCloud(result.inlier_points, camera_header)));
  }
  if (features_pub_.getNumSubscribers() > 0)
    features_pub_.publish(cv_bridge::CvImage(left->header, "bgr8", drawFeatures(left_grey, result)).toImageMsg());

  const double wrapper_ms = wrapper_ms_so_far + millisecondsSince(started);
  const double latency_ms = (ros::Time::now() - stamp).toSec() * 1e3;
  info_pub_.publish(boost::make_shared<OdometryInfo>(makeInfoMsg(result, header, wrapper_ms, latency_ms)));
  const bool lost = !result.ok() && result.status != TrackingStatus::FirstFrame;
  health_.recordProcessed(healthClock(), lost, lost ? std::string(toString(result.status)) + ": " + result.reason : "",
                          result.times.total_ms + wrapper_ms, result.disparity_offset_px, result.right_scale_px);
}

void StereoOdometryRos::clearPath()
{
  path_.clear();
  if (path_pub_.getNumSubscribers() > 0)
  {
    auto path = boost::make_shared<nav_msgs::Path>();
    path->header.frame_id = ros_params_.odom_frame_id;
    path->header.stamp = last_stamp_;
    path_pub_.publish(path);
  }
}

void StereoOdometryRos::checkSync(const ros::WallTimerEvent&)
{
  const int synced = synced_count_.exchange(0);
  const int left = left_count_.exchange(0);
  const int right = right_count_.exchange(0);
  const int left_info = left_info_count_.exchange(0);
  const int right_info = right_info_count_.exchange(0);
  if (synced > 0 || left + right + left_info + right_info == 0)
    return;
  ROS_WARN_NAMED(name_,
                 "no synchronised stereo set in the last %.3g s, but received %d on %s, %d on %s, %d on %s, %d on %s. "
                 "%s",
                 ros_params_.sync_check_period, left, left_sub_.getTopic().c_str(), left_info,
                 left_info_sub_.getTopic().c_str(), right, right_sub_.getTopic().c_str(), right_info,
                 right_info_sub_.getTopic().c_str(),
                 ros_params_.approximate_sync
                     ? "Check that all 4 topics are published and their stamps are close (queue_size may be too small)."
                     : "ExactTime synchronisation needs equal stamps on all 4 topics; if they differ slightly, set "
                       "approximate_sync:=true.");
}

void StereoOdometryRos::recheckInputs(const ros::WallTimerEvent&)
{
  // A lazy publisher (image_proc/rectify, most drivers' nodelets) subscribes its own input only
  // in its connect callback. nodelet 1.10.0 (Debian 11) pauses a nodelet's callback queue while
  // its onInit runs and drops what is queued meanwhile: a rectifier loaded into this manager
  // after the odometry subscribed never hears of that subscriber and never subscribes image_raw
  // (nodelet 1.10.1 fixed it). Subscribing again makes the publisher's connect callback run now.
  const auto recheck = [this](image_transport::SubscriberFilter& input, const std::atomic<bool>& delivered,
                              SilentInput& state) {
    if (delivered)
      return;
    const std::uint32_t publishers = input.getNumPublishers();
    if (publishers == 0 || publishers != state.publishers)
    {
      state.publishers = publishers;
      state.silent_checks = 0;
      return;
    }
    if (++state.silent_checks < kSilentChecks || publishers == state.resubscribed_at)
      return;
    state.resubscribed_at = publishers;
    const std::string topic = input.getTopic();
    ROS_INFO_NAMED(name_,
                   "%s has %u publisher(s) but no image came in %.3g s: subscribing again (a lazy publisher in the "
                   "same nodelet manager may have missed the subscription)",
                   topic.c_str(), publishers, kSilentChecks * kInputRecheckPeriod);
    input.unsubscribe();
    input.subscribe(it_, topic, ros_params_.queue_size, image_hints_);
  };
  recheck(left_sub_, left_delivered_, left_silence_);
  recheck(right_sub_, right_delivered_, right_silence_);
  if (left_delivered_ && right_delivered_)
    input_recheck_timer_.stop();
}

void StereoOdometryRos::countDropped(const sensor_msgs::ImageConstPtr&, const sensor_msgs::CameraInfoConstPtr&,
                                     const sensor_msgs::ImageConstPtr&, const sensor_msgs::CameraInfoConstPtr&)
{
  ++dropped_count_;  // called with the synchroniser's lock held: only count here
}

void StereoOdometryRos::publishDiagnostics(const ros::WallTimerEvent&)
{
  diagnostics_->force_update();
}

void StereoOdometryRos::diagnoseTracking(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  std::lock_guard<std::mutex> lock(mutex_);
  health_.recordDropped(dropped_count_.exchange(0));
  const HealthStatus tracking = health_.tracking(healthClock());
  status.summary(static_cast<unsigned char>(tracking.level), tracking.message);
  status.add("processed sets", health_.processedTotal());
  status.add("lost frames", health_.lostTotal());
  status.addf("lost frames in the window", "%d of %d", health_.lostInWindow(), health_.framesInWindow());
  status.add("last loss", health_.lastLoss());
  status.add("rejected sets", health_.rejectedTotal());
  status.add("last rejection", health_.lastRejection());
  if (!ros_params_.approximate_sync)
    status.add("dropped sets (incomplete, not synchronised)", health_.droppedTotal());
  else
    status.add("dropped sets (incomplete, not synchronised)", "not counted with approximate_sync");
  status.addf("disparity offset [px]", "%.4f", health_.disparityOffsetPx());
  status.addf("right-image scale [px]", "%.4f", health_.rightScalePx());
}

void StereoOdometryRos::diagnoseProcessingTime(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const HealthStatus time = health_.processingTime();
  status.summary(static_cast<unsigned char>(time.level), time.message);
  status.addf("median [ms]", "%.2f", health_.medianProcessingMs());
  status.addf("max [ms]", "%.2f", health_.maxProcessingMs());
  status.addf("budget [ms]", "%.2f", ros_params_.diagnostics.time_budget_ms);
  status.add("frames in the window", health_.framesInWindow());
  status.addf("busy share of the time [%]", "%.0f", 100.0 * health_.busyShare());
}

bool StereoOdometryRos::resetPose(std_srvs::Empty::Request&, std_srvs::Empty::Response&)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (odometry_)
    odometry_->reset();
  pending_pose_cam_ = Eigen::Isometry3d::Identity();
  clearPath();
  has_last_output_ = false;
  ROS_INFO_NAMED(name_, "reset_pose: pose set to the identity, path cleared");
  return true;
}

bool StereoOdometryRos::setPose(msd_vo::SetPose::Request& request, msd_vo::SetPose::Response& response)
{
  const geometry_msgs::Pose& p = request.pose;
  const Eigen::Vector3d position(p.position.x, p.position.y, p.position.z);
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  if (!position.allFinite() || !q.coeffs().allFinite() || q.norm() < 1e-6)
  {
    response.success = false;
    response.message = "pose rejected: the position must be finite and the quaternion non-zero and finite";
    return true;
  }
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.linear() = q.normalized().toRotationMatrix();
  base.translation() = position;

  std::lock_guard<std::mutex> lock(mutex_);
  const Eigen::Isometry3d camera = baseToCamera(T_base_cam_, base);
  if (odometry_)
    odometry_->setPose(camera);
  else
    pending_pose_cam_ = camera;
  std::ostringstream message;
  message << ros_params_.base_frame_id << " set to (" << position.x() << ", " << position.y() << ", " << position.z()
          << ") m in " << ros_params_.odom_frame_id << "; tracking continues";
  response.success = true;
  response.message = message.str();
  ROS_INFO_NAMED(name_, "set_pose: %s", response.message.c_str());
  return true;
}

void StereoOdometryRos::reconfigure(Config& config, uint32_t)
{
  std::lock_guard<std::mutex> lock(mutex_);
  StereoOdometryParams changed = params_;
  fromConfig(config, changed);
  const std::string bad = changed.validate();
  if (!bad.empty())
  {
    ROS_ERROR_NAMED(name_, "dynamic_reconfigure: rejected (%s); keeping the previous values", bad.c_str());
    toConfig(params_, ros_params_.publish_tf, config);  // the server then reports the values in force
    return;
  }
  const std::string changes = changedParameters(params_, changed);
  if (!changes.empty())
  {
    params_ = changed;
    if (odometry_)
      odometry_->setParams(params_);
    ROS_INFO_NAMED(name_, "dynamic_reconfigure: %s; tracking restarts from the current pose", changes.c_str());
  }
  if (config.publish_tf != ros_params_.publish_tf)
  {
    ros_params_.publish_tf = config.publish_tf;
    ROS_INFO_NAMED(name_, "dynamic_reconfigure: publish_tf %s", ros_params_.publish_tf ? "on" : "off");
  }
}

}  // namespace msd_vo
