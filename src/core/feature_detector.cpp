#include "msd_vo/core/feature_detector.h"

#include "msd_vo/core/parameter_check.h"

#include <opencv2/features2d.hpp>

#include <algorithm>
#include <cmath>
#include <cassert>
#include <sstream>

namespace msd_vo
{

namespace
{

// FAST's circle has radius 3: it never reports a corner closer than this to the
// edge of the image it is given, so a ROI padded by this much covers its interior.
constexpr int kFastRadius = 3;

/// ceil(a / b) for a >= 0, b > 0.
int ceilDiv(int a, int b)
{
  return (a + b - 1) / b;
}

/// Cell count along one axis: the length split into cells of about cell_size.
int cellsAlong(int length, int cell_size)
{
  return std::max(1, (length + cell_size / 2) / cell_size);
}

/// Runs FAST on rect padded by kFastRadius (clipped to the image) and appends the
/// corners that lie inside rect to out, in image coordinates.
void fastInRect(const cv::Mat& image, const cv::Rect& rect, int threshold, bool nonmax,
                std::vector<cv::KeyPoint>& scratch, std::vector<cv::KeyPoint>& out)
{
  const cv::Rect padded =
      cv::Rect(rect.x - kFastRadius, rect.y - kFastRadius, rect.width + 2 * kFastRadius,
               rect.height + 2 * kFastRadius) &
      cv::Rect(0, 0, image.cols, image.rows);
  cv::FAST(image(padded), scratch, threshold, nonmax, cv::FastFeatureDetector::TYPE_9_16);
  for (cv::KeyPoint& kp : scratch)
  {
    kp.pt.x += static_cast<float>(padded.x);
    kp.pt.y += static_cast<float>(padded.y);
    if (rect.contains(cv::Point(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y))))
    {
      out.push_back(kp);
    }
  }
}

}  // namespace

std::string DetectorParams::validate() const
{
  ParameterCheck check;
  check.inRange("detector/fast_threshold", fast_threshold, 1, 254)
      .rule(fast_threshold_low >= 1 && fast_threshold_low <= fast_threshold, "detector/fast_threshold_low",
            fast_threshold_low, "must be in [1, detector/fast_threshold = " + ParameterCheck::text(fast_threshold) + "]")
      .inRange("detector/cell_size_px", cell_size_px, 1, 100000)
      .inRange("detector/max_corners_per_cell", max_corners_per_cell, 1, 100000)
      .rule(min_corners_per_cell >= 0 && min_corners_per_cell <= max_corners_per_cell, "detector/min_corners_per_cell",
            min_corners_per_cell,
            "must be in [0, detector/max_corners_per_cell = " + ParameterCheck::text(max_corners_per_cell) + "]")
      .inRange("detector/threshold_reference_grey", threshold_reference_grey, 0.0, 255.0);
  return check.message();
}

DetectionGrid::DetectionGrid(cv::Size image_size, int border_px, int cell_size_px)
{
  assert(border_px >= 0 && cell_size_px >= 1);
  const int width = image_size.width - 2 * border_px;
  const int height = image_size.height - 2 * border_px;
  if (width <= 0 || height <= 0)
  {
    return;
  }
  region = cv::Rect(border_px, border_px, width, height);
  columns = cellsAlong(width, cell_size_px);
  rows = cellsAlong(height, cell_size_px);
}

cv::Rect DetectionGrid::cellRect(int index) const
{
  assert(index >= 0 && index < cellCount());
  const int i = index % columns;
  const int j = index / columns;
  const int x0 = ceilDiv(i * region.width, columns);
  const int x1 = ceilDiv((i + 1) * region.width, columns);
  const int y0 = ceilDiv(j * region.height, rows);
  const int y1 = ceilDiv((j + 1) * region.height, rows);
  return cv::Rect(region.x + x0, region.y + y0, x1 - x0, y1 - y0);
}

FeatureDetector::FeatureDetector(const DetectorParams& params) : params_(params)
{
  assert(params_.validate().empty());
}

void FeatureDetector::keepStrongest(std::vector<cv::KeyPoint>& cell, std::vector<cv::KeyPoint>& corners) const
{
  // A total order (score, then position) makes the output independent of the
  // sort algorithm and of FAST's internal order.
  std::sort(cell.begin(), cell.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (a.response != b.response)
    {
      return a.response > b.response;
    }
    if (a.pt.y != b.pt.y)
    {
      return a.pt.y < b.pt.y;
    }
    return a.pt.x < b.pt.x;
  });
  const size_t keep = std::min(cell.size(), static_cast<size_t>(params_.max_corners_per_cell));
  corners.insert(corners.end(), cell.begin(), cell.begin() + static_cast<std::ptrdiff_t>(keep));
}

void FeatureDetector::detect(const cv::Mat& image, int border_px, std::vector<cv::KeyPoint>& corners)
{
  assert(border_px >= 0);
  corners.clear();
  if (image.empty() || image.type() != CV_8UC1)
  {
    return;
  }
  const DetectionGrid grid(image.size(), std::max(border_px, 0), params_.cell_size_px);
  const int cell_count = grid.cellCount();
  if (cell_count == 0)
  {
    return;
  }

  // One FAST pass over the whole region: cv::FAST costs about twice as much per
  // pixel on a 38x38 ROI as on a full-width strip, so cells are re-run only when
  // they need the low threshold, and then as horizontal runs of such cells.
  int high = params_.fast_threshold;
  int low = params_.fast_threshold_low;
  if (params_.threshold_reference_grey > 0.0)
  {
    // FAST compares grey differences with the threshold; a gain g scales them by g, and the mean
    // grey by the same g, so the scaled thresholds find the same corners.
    const double scale = cv::mean(image(grid.region))[0] / params_.threshold_reference_grey;
    high = std::clamp(static_cast<int>(std::lround(high * scale)), 1, 254);
    low = std::clamp(static_cast<int>(std::lround(low * scale)), 1, high);
  }
  raw_.clear();
  fastInRect(image, grid.region, high, params_.nonmax_suppression, fast_out_, raw_);

  cell_start_.assign(static_cast<size_t>(cell_count) + 1, 0);
  for (const cv::KeyPoint& kp : raw_)
  {
    ++cell_start_[grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y)) + 1];
  }
  const bool can_lower = low < high;
  low_cell_.assign(static_cast<size_t>(cell_count), 0);
  for (int c = 0; c < cell_count; ++c)
  {
    low_cell_[c] = can_lower && cell_start_[c + 1] < params_.min_corners_per_cell;
  }

  // Candidates: the high-threshold corners of the other cells, then the
  // low-threshold corners of the low cells, which replace theirs.
  candidates_.clear();
  for (const cv::KeyPoint& kp : raw_)
  {
    if (!low_cell_[grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y))])
    {
      candidates_.push_back(kp);
    }
  }
  for (int j = 0; j < grid.rows; ++j)
  {
    int i = 0;
    while (i < grid.columns)
    {
      if (!low_cell_[j * grid.columns + i])
      {
        ++i;
        continue;
      }
      const int first = i;
      while (i < grid.columns && low_cell_[j * grid.columns + i])
      {
        ++i;
      }
      const cv::Rect run = grid.cellRect(j * grid.columns + first) | grid.cellRect(j * grid.columns + i - 1);
      fastInRect(image, run, low, params_.nonmax_suppression, fast_out_, candidates_);
    }
  }

  // Counting sort of the candidates by cell (stable, so deterministic).
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  for (const cv::KeyPoint& kp : candidates_)
  {
    ++cell_start_[grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y)) + 1];
  }
  for (int c = 0; c < cell_count; ++c)
  {
    cell_start_[c + 1] += cell_start_[c];
  }
  order_.resize(candidates_.size());
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t k = 0; k < candidates_.size(); ++k)
  {
    const cv::KeyPoint& kp = candidates_[k];
    order_[cursor_[grid.cellIndex(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y))]++] = static_cast<int>(k);
  }

  for (int c = 0; c < cell_count; ++c)
  {
    cell_.clear();
    for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k)
    {
      cell_.push_back(candidates_[order_[k]]);
    }
    keepStrongest(cell_, corners);
  }
}

}  // namespace msd_vo
