#include "msd_vo/core/sliding_window.h"

#include "msd_vo/core/stereo_reprojection_cost.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <tuple>

namespace msd_vo
{

SlidingWindow::SlidingWindow(const WindowParams& params) : params_(params), adjuster_(params)
{
}

void SlidingWindow::clear()
{
  keyframes_.clear();
  tracks_.clear();
  rejected_.clear();
  keyframe_count_ = 0;
}

bool SlidingWindow::accepted(int track)
{
  auto found = rejected_.find(track);
  if (found == rejected_.end())
    return true;
  found->second = keyframe_count_;
  return false;
}

void SlidingWindow::restart(const Eigen::Isometry3d& pose)
{
  clear();
  keyframes_.emplace_back();
  keyframes_.back().pose = pose;
}

void SlidingWindow::observeNewest(const TrackObservation& observation)
{
  if (keyframes_.empty() || !accepted(observation.track))
    return;
  keyframes_.back().observations.push_back(observation);
  ++tracks_[observation.track].observations;
}

void SlidingWindow::addKeyframe(const Eigen::Isometry3d& pose, const std::vector<TrackObservation>& observations)
{
  ++keyframe_count_;
  keyframes_.emplace_back();
  keyframes_.back().pose = pose;
  for (const TrackObservation& o : observations)
  {
    if (!accepted(o.track))
      continue;
    keyframes_.back().observations.push_back(o);
    ++tracks_[o.track].observations;
  }
  for (auto it = rejected_.begin(); it != rejected_.end();)
    it = keyframe_count_ - it->second > params_.window_size ? rejected_.erase(it) : std::next(it);
  while (static_cast<int>(keyframes_.size()) > params_.window_size)
    dropOldest();
}

void SlidingWindow::dropOldest()
{
  for (const TrackObservation& o : keyframes_.front().observations)
  {
    auto track = tracks_.find(o.track);
    if (track != tracks_.end() && --track->second.observations <= 0)
      tracks_.erase(track);
  }
  keyframes_.pop_front();
}

WindowSolution SlidingWindow::refine(const StereoCamera& camera)
{
  // The problem in a deterministic order: keyframes oldest first, observations as they came.
  problem_.poses.clear();
  problem_.points.clear();
  problem_.observations.clear();
  problem_tracks_.clear();
  point_of_track_.clear();
  for (int f = 0; f < static_cast<int>(keyframes_.size()); ++f)
  {
    const Keyframe& keyframe = keyframes_[f];
    problem_.poses.push_back(keyframe.pose);
    for (const TrackObservation& o : keyframe.observations)
    {
      const Track& track = tracks_[o.track];
      if (track.observations < params_.min_track_keyframes)
        continue;
      auto found = point_of_track_.find(o.track);
      if (found == point_of_track_.end())
      {
        Eigen::Vector3d point = track.point;
        if (!track.has_point)
        {
          // Not refined yet: triangulated from its oldest observation in the window.
          const double disparity = o.left.x() - o.right.x();
          if (!(disparity > 0.0))
            continue;
          point = keyframe.pose * camera.triangulate(o.left.x(), 0.5 * (o.left.y() + o.right.y()), disparity);
        }
        found = point_of_track_.emplace(o.track, static_cast<int>(problem_.points.size())).first;
        problem_.points.push_back(point);
        problem_tracks_.push_back(o.track);
      }
      WindowObservation w;
      w.keyframe = f;
      w.point = found->second;
      w.left = o.left;
      w.right = o.right;
      problem_.observations.push_back(w);
    }
  }
  WindowSolution solution = adjuster_.solve(camera, problem_);
  if (solution.status != WindowStatus::Refined)
    return solution;
  for (int f = 0; f < static_cast<int>(keyframes_.size()); ++f)
    keyframes_[f].pose = solution.poses[f];
  for (int i = 0; i < static_cast<int>(problem_tracks_.size()); ++i)
  {
    Track& track = tracks_[problem_tracks_[i]];
    track.point = solution.points[i];
    track.has_point = true;
  }
  const bool drop_observations = params_.outlier_median_factor > 0.0 &&
                                 static_cast<int>(problem_tracks_.size()) >= params_.outlier_min_points;
  if (drop_observations || params_.outlier_threshold_px > 0.0)
  {
    const std::vector<double> errors2 = squaredErrors(camera, solution);
    if (drop_observations)
      solution.rejected_observations = rejectOutlierObservations(errors2);
    if (params_.outlier_threshold_px > 0.0)
      solution.rejected_tracks = rejectOutlierTracks(errors2);
  }
  return solution;
}

std::vector<double> SlidingWindow::squaredErrors(const StereoCamera& camera, const WindowSolution& solution) const
{
  // The solver's residual (StereoCamera::stereoResidual, as StereoReprojectionFactor evaluates it)
  // at the refined poses; a point it cannot project (behind the camera) gets infinity.
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> cam_from_world;
  cam_from_world.reserve(solution.poses.size());
  for (const Eigen::Isometry3d& pose : solution.poses)
    cam_from_world.push_back(pose.inverse());
  std::vector<double> errors2(problem_.observations.size(), std::numeric_limits<double>::infinity());
  Eigen::Vector4d residual;
  Eigen::Matrix<double, 4, 3> jacobian;
  for (std::size_t i = 0; i < errors2.size(); ++i)
  {
    const WindowObservation& o = problem_.observations[i];
    const Eigen::Vector3d p = cam_from_world[o.keyframe] * solution.points[o.point];
    if (camera.stereoResidual(p, o.left, o.right, StereoReprojectionCost::kMinDepth, &residual, &jacobian))
      errors2[i] = residual.squaredNorm();
  }
  return errors2;
}

int SlidingWindow::rejectOutlierObservations(const std::vector<double>& errors2)
{
  if (errors2.empty())
    return 0;
  constexpr double kMinBoundPx = 0.5;  // WindowParams::outlier_median_factor
  std::vector<double> sorted = errors2;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double factor2 = params_.outlier_median_factor * params_.outlier_median_factor;
  const double bound2 = std::max(factor2 * sorted[sorted.size() / 2], kMinBoundPx * kMinBoundPx);
  int rejected = 0;
  for (std::size_t i = 0; i < errors2.size(); ++i)
  {
    if (errors2[i] <= bound2)
      continue;
    const WindowObservation& o = problem_.observations[i];
    const int id = problem_tracks_[o.point];
    std::vector<TrackObservation>& observations = keyframes_[o.keyframe].observations;
    const auto found = std::find_if(observations.begin(), observations.end(),
                                    [id](const TrackObservation& t) { return t.track == id; });
    if (found == observations.end())
      continue;
    observations.erase(found);
    const auto track = tracks_.find(id);
    if (track != tracks_.end() && --track->second.observations <= 0)
      tracks_.erase(track);
    ++rejected;
  }
  return rejected;
}

int SlidingWindow::rejectOutlierTracks(const std::vector<double>& errors2)
{
  std::vector<char> outlier(problem_tracks_.size(), 0);
  const double threshold2 = params_.outlier_threshold_px * params_.outlier_threshold_px;
  for (std::size_t i = 0; i < errors2.size(); ++i)
  {
    if (errors2[i] > threshold2)
      outlier[problem_.observations[i].point] = 1;
  }
  int rejected = 0;
  for (std::size_t i = 0; i < outlier.size(); ++i)
  {
    if (!outlier[i])
      continue;
    const int id = problem_tracks_[i];
    rejected_[id] = keyframe_count_;
    tracks_.erase(id);
    ++rejected;
  }
  if (rejected == 0)
    return 0;
  for (Keyframe& keyframe : keyframes_)
  {
    auto& observations = keyframe.observations;
    observations.erase(std::remove_if(observations.begin(), observations.end(),
                                      [this](const TrackObservation& o) { return rejected_.count(o.track) > 0; }),
                       observations.end());
  }
  return rejected;
}

void SlidingWindow::setPatch(int track, const cv::Mat& patch, double exposure, double disparity)
{
  auto found = tracks_.find(track);
  if (found == tracks_.end())
    return;
  patch.copyTo(found->second.patch);
  found->second.patch_exposure = exposure;
  found->second.patch_disparity = disparity;
}

cv::Mat SlidingWindow::patch(int track) const
{
  auto found = tracks_.find(track);
  return found == tracks_.end() ? cv::Mat() : found->second.patch;
}

double SlidingWindow::patchExposure(int track) const
{
  auto found = tracks_.find(track);
  return found == tracks_.end() || found->second.patch.empty() ? 1.0 : found->second.patch_exposure;
}

double SlidingWindow::patchDisparity(int track) const
{
  auto found = tracks_.find(track);
  return found == tracks_.end() || found->second.patch.empty() ? 0.0 : found->second.patch_disparity;
}

bool SlidingWindow::refinedPoint(int track, Eigen::Vector3d* point, int* observations) const
{
  auto found = tracks_.find(track);
  if (found == tracks_.end() || !found->second.has_point)
    return false;
  *point = found->second.point;
  *observations = found->second.observations;
  return true;
}

std::vector<int> SlidingWindow::rejoinTracks(const StereoCamera& camera,
                                            const std::vector<TrackObservation>& observations) const
{
  std::vector<int> rejoined(observations.size(), -1);
  if (!(params_.rejoin_tracks_px > 0.0) || keyframes_.empty() || observations.empty())
    return rejoined;
  const Keyframe& newest = keyframes_.back();
  std::vector<int> seen;
  seen.reserve(newest.observations.size());
  for (const TrackObservation& o : newest.observations)
    seen.push_back(o.track);
  std::sort(seen.begin(), seen.end());
  // The candidates in the order of their ids, so that the result does not depend on the hash map's.
  struct Projection
  {
    int track;
    Eigen::Vector2d left;
    Eigen::Vector2d right;
  };
  std::vector<Projection> projections;
  const Eigen::Isometry3d cam_from_world = newest.pose.inverse();
  for (const auto& entry : tracks_)
  {
    if (!entry.second.has_point || std::binary_search(seen.begin(), seen.end(), entry.first))
      continue;
    const Eigen::Vector3d p = cam_from_world * entry.second.point;
    if (!(p.z() > StereoReprojectionCost::kMinDepth))
      continue;
    projections.push_back(Projection{ entry.first, camera.projectLeft(p), camera.projectRight(p) });
  }
  std::sort(projections.begin(), projections.end(),
            [](const Projection& a, const Projection& b) { return a.track < b.track; });
  // Every pair within the tolerance, nearest first (ties by observation, then track). A plain
  // double loop: a few hundred tracks against a few dozen observations a frame, where building a
  // kd-tree would cost more than it saves; the greedy assignment on top is no library's.
  struct Pair
  {
    double distance2;
    int observation;
    int projection;
  };
  std::vector<Pair> pairs;
  const double tolerance = params_.rejoin_tracks_px;
  for (int i = 0; i < static_cast<int>(observations.size()); ++i)
  {
    const TrackObservation& o = observations[i];
    for (int j = 0; j < static_cast<int>(projections.size()); ++j)
    {
      const Eigen::Vector2d dl = projections[j].left - o.left;
      const double dr = projections[j].right.x() - o.right.x();
      if (std::abs(dl.x()) <= tolerance && std::abs(dl.y()) <= tolerance && std::abs(dr) <= tolerance)
        pairs.push_back(Pair{ dl.squaredNorm() + dr * dr, i, j });
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return std::tie(a.distance2, a.observation, a.projection) < std::tie(b.distance2, b.observation, b.projection);
  });
  std::vector<char> taken(projections.size(), 0);
  for (const Pair& pair : pairs)
  {
    if (rejoined[pair.observation] >= 0 || taken[pair.projection])
      continue;
    rejoined[pair.observation] = projections[pair.projection].track;
    taken[pair.projection] = 1;
  }
  return rejoined;
}

void SlidingWindow::transform(const Eigen::Isometry3d& new_from_old)
{
  for (Keyframe& keyframe : keyframes_)
    keyframe.pose = new_from_old * keyframe.pose;
  for (auto& track : tracks_)
    track.second.point = new_from_old * track.second.point;
}

}  // namespace msd_vo
