// The synthetic drive the core tests run on, rendered in memory with the dataset layer.

#ifndef MSD_VO_TEST_CORE_SYNTHETIC_DRIVE_H
#define MSD_VO_TEST_CORE_SYNTHETIC_DRIVE_H

#include "msd_vo/core/stereo_odometry.h"
#include "msd_vo/dataset/synthetic_sequence.h"

#include <opencv2/core.hpp>

#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <utility>
#include <vector>

namespace msd_vo
{

/**
 * A drive of @p frames frames at 10 Hz without a stop, 480 x 160 px cut from the middle of the
 * default KITTI-like camera (fx = 718.9 px, baseline 0.537 m), default photometric effects.
 * Rendering takes about 0.1 s a frame; keep one instance per test program (a function-local static).
 */
struct SyntheticDrive
{
  SyntheticSequenceOptions options;
  SyntheticTrajectory trajectory;
  std::vector<Eigen::Isometry3d> ground_truth;
  std::vector<cv::Mat> left;
  std::vector<cv::Mat> right;
  std::unique_ptr<SyntheticWorld> world;

  using TrajectoryMaker = std::function<SyntheticTrajectory(const SyntheticSequenceOptions&)>;

  explicit SyntheticDrive(int frames) : SyntheticDrive(frames, 480, 160, &makeSyntheticTrajectory)
  {
  }

  /// Another size cut from the middle of the same camera, and another trajectory (e.g. a scenario
  /// of msd_vo/sim/scenarios.h: the test then links msd_vo_sim).
  SyntheticDrive(int frames, int width, int height, const TrajectoryMaker& make)
    : SyntheticDrive(cropped(frames, width, height), make, 0, frames)
  {
  }

  /// The drive of @p drive_options (e.g. the defaults of make_synthetic_sequence) with only its
  /// frames [first_rendered, last_rendered) rendered (the others stay empty images).
  SyntheticDrive(const SyntheticSequenceOptions& drive_options, const TrajectoryMaker& make, int first_rendered,
                 int last_rendered)
    : options(drive_options)
  {
    trajectory = make(options);
    ground_truth = trajectory.groundTruth();
    world = std::make_unique<SyntheticWorld>(makeSyntheticWorld(options, trajectory));
    left.resize(options.frames);
    right.resize(options.frames);
    for (int i = first_rendered; i < last_rendered; ++i)
      renderSyntheticFrame(*world, options, trajectory, i, left[i], right[i]);
  }

  static SyntheticSequenceOptions cropped(int frames, int width, int height)
  {
    SyntheticSequenceOptions options;
    options.cropImages(width, height);
    options.frames = frames;
    options.trajectory.stop_frames = 0;
    return options;
  }

  /// Capture time of frame @p i [s].
  double stamp(int i) const
  {
    return trajectory.times[i];
  }

  /// Processes frames [first, last) with @p odometry; appends their results to @p results when given.
  void feed(StereoOdometry& odometry, int first, int last, std::vector<FrameResult>* results = nullptr) const
  {
    for (int i = first; i < last; ++i)
    {
      FrameResult result = odometry.process(left[i], right[i], stamp(i));
      if (results)
        results->push_back(std::move(result));
    }
  }

  /// The whole drive through a new odometry with the default parameters.
  std::vector<FrameResult> run() const
  {
    StereoOdometry odometry(options.camera, StereoOdometryParams());
    std::vector<FrameResult> results;
    feed(odometry, 0, options.frames, &results);
    return results;
  }
};

}  // namespace msd_vo

#endif  // MSD_VO_TEST_CORE_SYNTHETIC_DRIVE_H
