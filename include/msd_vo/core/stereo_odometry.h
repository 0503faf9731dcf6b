#ifndef MSD_VO_CORE_STEREO_ODOMETRY_H
#define MSD_VO_CORE_STEREO_ODOMETRY_H

#include "msd_vo/core/bucketing.h"
#include "msd_vo/core/circle_matcher.h"
#include "msd_vo/core/feature_detector.h"
#include "msd_vo/core/frame_result.h"
#include "msd_vo/core/descriptor_extractor.h"
#include "msd_vo/core/gyro_prediction.h"
#include "msd_vo/core/msd_descriptor.h"
#include "msd_vo/core/sliding_window.h"
#include "msd_vo/core/stereo_camera.h"
#include "msd_vo/core/stereo_motion_estimator.h"
#include "msd_vo/core/subpixel_refinement.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Parameters of the frame-to-frame logic: reference frame, failure handling, threads.
struct OdometryParams
{
  /// The reference frame is kept (and matched against) while the median image motion of the
  /// inliers since the reference stays below this [px]: a camera standing still does not drift.
  double reference_min_flow_px = 2.0;
  int min_corners = 20;          ///< fewer corners in either image -> too_few_corners [count]
  int min_matches = 12;          ///< fewer circular matches after bucketing -> too_few_matches [count]
  /// A frame that failed still becomes the reference when it has this many stereo matches (its
  /// images are fine, the reference was the problem); otherwise the old reference stays [count].
  int min_reference_stereo_matches = 60;
  /// Variance given to each motion component of a frame that failed [m^2, rad^2]: large, finite.
  double failure_variance = 1e3;
  bool parallel_stereo = false;  ///< detect and describe the left and right image on two threads
  /// Disparity offset of the rectified pair to start from: every right-image u is corrected by
  /// minus this [px] (0: trust the calibration). With estimator/estimate_disparity_offset the
  /// pipeline refines it frame by frame while the camera moves.
  double disparity_offset_px = 0.0;
  /// How far the true offset may be from disparity_offset_px [px] (1 sigma): the prior of the
  /// learnt offset, so that the first few frames cannot pull it far.
  double disparity_offset_std_px = 0.1;
  /// Bound on the accumulated information of the learnt offset [1/px^2]: the larger, the longer its
  /// memory (a frame of KITTI-like driving adds a few hundred).
  double disparity_offset_max_information = 3e3;
  /// The learnt offset is applied only while it differs from disparity_offset_px by more than this
  /// [px], >= 0 (0: always); until then disparity_offset_px is. On rendered pairs, which have none,
  /// the learnt value wanders with the scene by 0.02-0.03 px (1 sigma), and every such wander
  /// scales the translation; a real offset (0.18-0.22 px on the two KITTI clips) passes it within
  /// the first frames (README, Sliding window).
  double disparity_offset_min_px = 0.06;
  /// Right-image scale correction to start from (estimator/estimate_right_scale): every right-image
  /// u is moved by minus this times (u - cx) / cx [px] (0: trust the calibration).
  double right_scale_px = 0.0;
  /// How far the true correction may be from right_scale_px [px] (1 sigma), its prior.
  double right_scale_std_px = 0.1;
  /// Bound on the accumulated information of the learnt correction [1/px^2] (a KITTI frame adds
  /// about 500): a long memory, because every frame pair's rotation depends on it.
  double right_scale_max_information = 1e5;
  /// The learnt correction is applied only by what its size exceeds this by [px], >= 0. With a
  /// calibration that is right the learnt value wanders by a few hundredths of a pixel, and each
  /// of them turns every frame pair a little (0.013 deg per px and pair on KITTI); a real error
  /// (0.3-0.8 px on the KITTI clips) passes it.
  double right_scale_deadband_px = 0.1;

  /// @return empty when consistent, otherwise what to change.
  std::string validate() const;
};

/// @brief All parameters of the pipeline, one struct per stage (the YAML file has the same sections).
struct StereoOdometryParams
{
  DetectorParams detector;
  DescriptorParams descriptor;  ///< descriptor/type selects MSD (default), G-SURF, SURF, SIFT or ORB
  MatcherParams matcher;
  BucketingParams bucketing;
  RefinementParams refinement;
  EstimatorParams estimator;
  OdometryParams odometry;
  WindowParams window;  ///< sliding window of keyframes (local bundle adjustment); window_size 1 = off
  ImuParams imu;  ///< gyro-aided motion prediction (off by default)

  /// @return empty when every stage is consistent, otherwise the first problem and what to change.
  std::string validate() const;
};

/**
 * @brief The stereo visual odometry pipeline: feed rectified stereo pairs, get the motion.
 *
 * Per frame: FAST corners, MSD descriptors (or another DescriptorExtractor, descriptor/type), kd-tree stereo and circular matching against the
 * reference frame, bucketing, sub-pixel refinement, RANSAC + Gauss-Newton on the stereo
 * reprojection error. The pose is the left camera's (KITTI convention) in the world frame, which
 * is the left camera of the first frame unless setPose() says otherwise.
 *
 * Failure (status other than Ok, FirstFrame, InvalidInput): the motion is the constant-velocity
 * prediction (the last good motion, scaled to the time step), flagged by the status, with
 * failure_variance on the diagonal of its covariance. The next good frame recovers: it is
 * matched against the last reference frame (or this frame, when it had enough stereo matches).
 *
 * Motion prediction (the centre of the temporal search window, the start of RANSAC and Gauss-Newton,
 * and the motion of a failed frame): constant velocity; with imu/enabled and gyro samples given
 * through addGyroSample() (and the IMU's rotation through setCameraFromImu()) that cover the frame
 * interval, the rotation comes from the integrated gyro instead and the translation stays constant
 * velocity. Whenever the gyro cannot give the rotation (no samples, stopped, a gap longer than
 * imu/max_gap, ...) the frame falls back to constant velocity; FrameResult::prediction and
 * prediction_reason say which was used and why not the gyro.
 *
 * Input problems (empty, not 8-bit grey, size mismatch, image too small, non-finite stamp, stamp
 * equal to the last one) give InvalidInput and leave the state untouched. A stamp earlier than the
 * last one (a looping bag) resets the odometry: that frame is a FirstFrame with a reason.
 *
 * Not thread-safe: one thread calls process() (which may use a second thread internally).
 */
class StereoOdometry
{
public:
  /// @throws std::invalid_argument when the camera or the parameters are invalid (the message
  ///         says what to change); validate them first to avoid it.
  StereoOdometry(const StereoCamera& camera, const StereoOdometryParams& params);
  ~StereoOdometry();
  StereoOdometry(const StereoOdometry&) = delete;
  StereoOdometry& operator=(const StereoOdometry&) = delete;

  /**
   * @brief Processes one rectified stereo pair.
   * @param left, right 8-bit grey images (CV_8UC1) of the same size, rectified; copied
   * @param stamp capture time [s], increasing
   */
  FrameResult process(const cv::Mat& left, const cv::Mat& right, double stamp);

  /// @brief Forgets all frames and the learnt disparity offset; the next frame starts again at the identity pose.
  void reset();

  /// @brief Continues from @p pose (world frame) for the last processed frame; tracking goes on.
  void setPose(const Eigen::Isometry3d& pose);

  /// @brief Replaces the camera (e.g. new camera_info); resets when it changed.
  void setCamera(const StereoCamera& camera);

  /**
   * @brief Adds one gyro sample for the motion prediction (ignored, and rejected with the reason,
   *        while imu/enabled is false). Samples must come in stamp order; see GyroIntegrator for
   *        what is rejected.
   * @param stamp IMU clock [s] (camera time = stamp + imu/time_offset)
   * @param rate angular rate in the IMU frame [rad/s]
   */
  GyroSampleStatus addGyroSample(double stamp, const Eigen::Vector3d& rate);

  /// @brief Rotation of the IMU frame into the left camera's optical frame (camera <- IMU).
  void setCameraFromImu(const Eigen::Quaterniond& camera_from_imu);

  /// @brief The gyro integrator (samples, bias estimate, camera <- IMU rotation).
  const GyroIntegrator& gyro() const
  {
    return gyro_;
  }

  /// @brief Replaces the parameters; keeps the pose, restarts tracking from the next frame.
  /// @throws std::invalid_argument when they are invalid.
  void setParams(const StereoOdometryParams& params);

  const Eigen::Isometry3d& pose() const
  {
    return pose_;
  }
  const StereoCamera& camera() const
  {
    return camera_;
  }
  const StereoOdometryParams& params() const
  {
    return params_;
  }
  /// @brief The correspondences the last frame gave the estimator (for benchmarks and diagnostics).
  const std::vector<StereoCorrespondence>& lastCorrespondences() const
  {
    return correspondences_;
  }

  /**
   * @brief Why process() would refuse these images and this stamp (status InvalidInput): an empty
   *        image, not 8-bit grey, differing sizes, smaller than the descriptor patch, a stamp that is
   *        not finite or repeats the last frame's; empty when they can be processed.
   */
  std::string checkInput(const cv::Mat& left, const cv::Mat& right, double stamp) const;

private:
  struct Frame;
  struct ImageWorker;

  /// Forgets the reference, the last frame, the velocity and the learnt disparity offset; keeps the pose.
  void restartTracking();
  void extractFeatures(FrameResult& result);
  Eigen::Isometry3d constantVelocityMotion(double stamp) const;
  /// The motion prediction for a frame at @p stamp: constant velocity, with the gyro's rotation when it has one.
  void predictMotion(double stamp);
  /// Where the reference features should appear in this frame, and the reference -> current prior,
  /// from the prediction of predictMotion().
  void predictReference(std::vector<cv::Point2f>& predicted, Eigen::Isometry3d& cur_from_ref_prior) const;
  void buildCorrespondences(const std::vector<QuadMatch>& quads);
  /// Sets brightness_ratio_ from the patches of @p quads (see FrameResult::exposure_change).
  void measureBrightness(const std::vector<QuadMatch>& quads);
  /// A frame without a verified motion: it moves by the prediction (or, with @p rotation_only, by
  /// that rotation and the prediction's translation) with the failure variance.
  void fail(FrameResult& result, TrackingStatus status, const std::string& reason,
            const MotionEstimate* rotation_only = nullptr);
  void finish(FrameResult& result, const Eigen::Isometry3d& pose, const Eigen::Isometry3d& motion);
  void makeReference(FrameResult& result);
  /// Continues the feature tracks of the inliers into the current frame (track ids and ages, their
  /// statistics in @p result) and, with the window, adds a keyframe and refines it: @p pose (the
  /// frame-to-frame estimate) and the covariances of @p result take the window's values when it
  /// solved, and stay otherwise.
  void trackAndRefine(const MotionEstimate& estimate, bool keyframe, Eigen::Isometry3d* pose, FrameResult& result);
  /// Per correspondence, the index into rejoin_candidates_ of the window track that its reference
  /// observation continues (window/rejoin_tracks_px, rejoin_max_shift_px), -1 for none.
  std::vector<int> rejoinedTracks(const MotionEstimate& estimate, SubpixelRefiner& refiner);
  /// Refines a track's observation in @p frame (near the left and right keypoints given) against
  /// the track's patch, the frame's right image @p right_ratio times as bright as its left; the right
  /// u corrected as the correspondences are. On entry @p observation holds the frame pair's own
  /// positions, whose disparity scales the patch (window/scale_track_patches). False (nothing
  /// written) without a patch or when a refinement fails.
  bool refineAgainstTrackPatch(int track, const Frame& frame, int left_keypoint, int right_keypoint, double right_ratio,
                               SubpixelRefiner& refiner, TrackObservation* observation) const;

  StereoCamera camera_;
  StereoOdometryParams params_;
  std::unique_ptr<ImageWorker> workers_[2];  // left, right
  std::unique_ptr<CircleMatcher> matcher_;
  std::unique_ptr<StereoMotionEstimator> estimator_;
  std::unique_ptr<Frame> current_;
  std::unique_ptr<Frame> reference_;
  std::unique_ptr<SlidingWindow> window_;
  int next_track_id_ = 0;

  bool has_reference_ = false;
  bool has_last_frame_ = false;
  double last_stamp_ = 0.0;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();       // world <- last processed frame
  Covariance6d pose_covariance_ = Covariance6d::Zero();
  bool has_velocity_ = false;
  Eigen::Isometry3d last_motion_ = Eigen::Isometry3d::Identity();  // previous <- last, of the last good frame
  double last_motion_dt_ = 0.0;
  // The prediction of the frame being processed (set by predictMotion).
  Eigen::Isometry3d predicted_motion_ = Eigen::Isometry3d::Identity();
  PredictionSource prediction_ = PredictionSource::None;
  std::string prediction_reason_;
  GyroIntegrator gyro_;
  bool last_frame_visual_ = false;  // the last frame's pose was estimated from images (not coasted)
  int gyro_rejected_ = 0;           // gyro samples rejected since the last frame
  std::string gyro_last_rejection_;
  double disparity_offset_ = 0.0;              // learnt shift of the right image's u [px]
  double disparity_offset_information_ = 0.0;  // [1/px^2]
  double right_scale_ = 0.0;                   // learnt right-image scale correction [px at u = 0]
  double right_scale_information_ = 0.0;       // [1/px^2]

  // Per-frame buffers, reused.
  std::vector<QuadMatch> quads_;
  std::vector<QuadMatch> bucketed_;
  std::vector<cv::Point2f> predicted_;
  std::vector<StereoCorrespondence> correspondences_;
  std::vector<Eigen::Vector2f> reference_pixels_;
  std::vector<std::pair<int, int>> correspondence_keypoints_;  // (left_ref, left_cur) keypoint of each correspondence
  std::vector<std::pair<int, int>> correspondence_right_;      // (right_ref, right_cur) keypoint of each one
  double correspondence_offset_ = 0.0;                         // disparity offset removed from their right u [px]
  double correspondence_scale_ = 0.0;                          // right-image scale correction applied to them [px]
  // Brightness of the reference left, reference right and current right image over the current
  // left one (median ratio of the matched patches' mean grey levels), 1 when unmeasured.
  double brightness_ratio_[3] = { 1.0, 1.0, 1.0 };
  std::vector<double> brightness_samples_[3];
  std::vector<TrackObservation> window_observations_;
  std::vector<TrackObservation> rejoin_candidates_;  // reference observations of untracked inliers
  std::vector<int> rejoin_inliers_;                   // their correspondence indices
  std::vector<int> track_ages_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_STEREO_ODOMETRY_H
