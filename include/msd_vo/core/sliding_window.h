#ifndef MSD_VO_CORE_SLIDING_WINDOW_H
#define MSD_VO_CORE_SLIDING_WINDOW_H

#include "msd_vo/core/stereo_camera.h"
#include "msd_vo/core/window_bundle_adjuster.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <deque>
#include <unordered_map>
#include <vector>

namespace msd_vo
{

/// @brief A stereo observation of a feature track by a keyframe.
struct TrackObservation
{
  int track = -1;                                   ///< track id (StereoOdometry numbers them)
  Eigen::Vector2d left = Eigen::Vector2d::Zero();   ///< left image [px]
  Eigen::Vector2d right = Eigen::Vector2d::Zero();  ///< right image, disparity offset removed [px]
};

/**
 * @brief The keyframe bookkeeping of the local bundle adjustment: the last window_size keyframes,
 *        what each observed of which feature track, and the tracks' refined 3-D points.
 *
 * Call order: restart() with the first keyframe; per new keyframe addKeyframe() then refine().
 * Between keyframes, observeNewest() adds the newest keyframe's observation of a track that is
 * born there (its first circle match to a later frame). The problem itself is built and solved by
 * WindowBundleAdjuster. Poses are world <- left camera.
 */
class SlidingWindow
{
public:
  explicit SlidingWindow(const WindowParams& params);

  /// @brief True when window_size > 1.
  bool enabled() const
  {
    return params_.window_size > 1;
  }

  /// @brief Forgets every keyframe and track.
  void clear();

  /// @brief Forgets everything and starts again from one keyframe at @p pose (world <- camera).
  void restart(const Eigen::Isometry3d& pose);

  /// @brief Adds the newest keyframe's observation of @p observation.track (ignored without keyframe).
  void observeNewest(const TrackObservation& observation);

  /// @brief Appends a keyframe at @p pose with its observations; drops the oldest beyond window_size.
  void addKeyframe(const Eigen::Isometry3d& pose, const std::vector<TrackObservation>& observations);

  /**
   * @brief Solves the window; when it is Refined, the keyframe poses and track points take the
   *        refined values, the observations that do not fit them leave the window
   *        (WindowParams::outlier_median_factor, in a window of outlier_min_points or more) and
   *        then the tracks that do not (WindowParams::outlier_threshold_px); otherwise nothing
   *        changes.
   */
  WindowSolution refine(const StereoCamera& camera);

  /**
   * @brief Keeps a copy of @p patch as the appearance of @p track (ignored for an unknown track):
   *        every later observation is refined against it, so that all observations of a track are
   *        of one scene point (see SubpixelRefiner).
   * @param exposure brightness gain of the patch's image relative to an earlier frame the caller
   *        chooses (StereoOdometry: its first frame), for choosing the refinement's PatchCost
   * @param disparity the point's disparity in the patch's image pair [px], for scaling the patch to
   *        a later view of the point (scaledPatch()); 0 when unknown
   */
  void setPatch(int track, const cv::Mat& patch, double exposure = 1.0, double disparity = 0.0);

  /// @brief The patch given to setPatch() for @p track; empty when there is none.
  cv::Mat patch(int track) const;
  /// @brief The exposure given to setPatch() with the patch of @p track; 1 when there is none.
  double patchExposure(int track) const;
  /// @brief The disparity given to setPatch() with the patch of @p track; 0 when there is none.
  double patchDisparity(int track) const;

  /**
   * @brief The refined point of @p track (world frame) and how many window keyframes observed it.
   * @return false when the track is not in the window or has no refined point yet
   */
  bool refinedPoint(int track, Eigen::Vector3d* point, int* observations) const;

  /**
   * @brief The window tracks that the newest keyframe's @p observations continue (their track
   *        fields are ignored): a track continued has a refined point, was not observed by the newest
   *        keyframe, and its point projects into the newest keyframe within
   *        WindowParams::rejoin_tracks_px of the observation in the left and the right image. The
   *        nearest pairs are taken first, each track and each observation once.
   * @return per observation the track id, -1 where none (all -1 when rejoin_tracks_px is 0)
   */
  std::vector<int> rejoinTracks(const StereoCamera& camera, const std::vector<TrackObservation>& observations) const;

  /// @brief Moves every pose and point: world_new = @p new_from_old * world_old (setPose()).
  void transform(const Eigen::Isometry3d& new_from_old);

  int keyframes() const
  {
    return static_cast<int>(keyframes_.size());
  }
  int tracks() const
  {
    return static_cast<int>(tracks_.size());
  }

private:
  struct Keyframe
  {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    std::vector<TrackObservation> observations;
  };
  struct Track
  {
    Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< world frame [m], when has_point
    bool has_point = false;
    int observations = 0;  ///< in the window's keyframes
    cv::Mat patch;         ///< appearance where the track was born (left image)
    double patch_exposure = 1.0;
    double patch_disparity = 0.0;  ///< [px]
  };

  void dropOldest();
  /// The squared stereo reprojection error of each problem_ observation at @p solution [px^2];
  /// infinity where its point cannot be projected.
  std::vector<double> squaredErrors(const StereoCamera& camera, const WindowSolution& solution) const;
  /// Removes every track with an observation beyond outlier_threshold_px (@p errors2, squaredErrors());
  /// returns how many.
  int rejectOutlierTracks(const std::vector<double>& errors2);
  /// Removes every observation beyond outlier_median_factor times the median error (@p errors2,
  /// squaredErrors()); a track left without one goes too. Returns how many.
  int rejectOutlierObservations(const std::vector<double>& errors2);
  /// False for a track that was rejected (its observation is dropped); keeps the rejection alive.
  bool accepted(int track);

  WindowParams params_;
  WindowBundleAdjuster adjuster_;
  std::deque<Keyframe> keyframes_;
  std::unordered_map<int, Track> tracks_;
  /// Tracks that failed the outlier test: id -> keyframe_count_ when last offered. An id is
  /// forgotten once it has not been offered for window_size keyframes.
  std::unordered_map<int, long> rejected_;
  long keyframe_count_ = 0;  ///< keyframes added since clear()
  // Per refine(), reused.
  WindowProblem problem_;
  std::vector<int> problem_tracks_;  ///< track id of each problem point
  std::unordered_map<int, int> point_of_track_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_SLIDING_WINDOW_H
