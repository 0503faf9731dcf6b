#include "msd_vo/core/subpixel_refinement.h"

#include "msd_vo/core/parameter_check.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace msd_vo
{

std::string RefinementParams::validate() const
{
  ParameterCheck check;
  check.inRange("refinement/patch_radius_px", patch_radius_px, 1, 15)
      .inRange("refinement/max_shift_px", max_shift_px, 0, 5)
      .atLeast("refinement/gain_change_threshold", gain_change_threshold, 0.0);
  return check.message();
}

PatchCost RefinementParams::costFor(double brightness_ratio) const
{
  return std::abs(brightness_ratio - 1.0) >= gain_change_threshold ? PatchCost::Ncc : PatchCost::ZeroMeanSsd;
}

namespace
{

bool inside(const cv::Mat& image, const cv::Point& p, int margin)
{
  return p.x - margin >= 0 && p.y - margin >= 0 && p.x + margin < image.cols && p.y + margin < image.rows;
}

// Vertex of the parabola through (-1, c_minus), (0, c_zero), (1, c_plus); 0 when not convex.
double parabolaVertex(double c_minus, double c_zero, double c_plus)
{
  const double curvature = c_minus - 2.0 * c_zero + c_plus;
  if (!(curvature > 0.0))
    return 0.0;
  const double offset = 0.5 * (c_minus - c_plus) / curvature;
  return std::max(-0.5, std::min(0.5, offset));
}

}  // namespace

SubpixelRefiner::SubpixelRefiner(const RefinementParams& params) : params_(params)
{
}

namespace
{

// Zero-mean SSD of a (2r+1)^2 patch (row by row, grey sum patch_sum) against the patch of target
// centred at p: insensitive to the brightness offset between cameras and frames (exposure), which
// plain SSD is not. Integer sums, so the order of summation does not matter. kRadius > 0 fixes the
// radius at compile time (fully unrolled rows: this cost is most of the match stage's refinement
// time); 0 takes it from r.
template <int kRadius>
double zeroMeanSsd(const uchar* patch, int patch_sum, const cv::Mat& target, const cv::Point& p, int r)
{
  if (kRadius > 0)
    r = kRadius;
  const int side = 2 * r + 1;
  int sum_t = 0;
  int sum_sq = 0;
  for (int dy = -r; dy <= r; ++dy, patch += side)
  {
    const uchar* t = target.ptr<uchar>(p.y + dy) + p.x - r;
    for (int i = 0; i < side; ++i)
    {
      const int vt = t[i];
      const int d = patch[i] - vt;
      sum_t += vt;
      sum_sq += d * d;
    }
  }
  const double n = side * side;
  const double mean_diff = (patch_sum - sum_t) / n;
  return sum_sq - n * mean_diff * mean_diff;
}

// 1 - the zero-mean normalised cross-correlation of the patch (grey sum patch_sum, sum of squares
// patch_square_sum) with the patch of target centred at p: in [0, 2], insensitive to a gain as well
// as an offset of the brightness. A flat target patch (no contrast) costs 2, as if uncorrelated.
double nccCost(const uchar* patch, int patch_sum, long long patch_square_sum, const cv::Mat& target,
               const cv::Point& p, int r)
{
  const int side = 2 * r + 1;
  long long sum_t = 0;
  long long sum_tt = 0;
  long long sum_pt = 0;
  for (int dy = -r; dy <= r; ++dy, patch += side)
  {
    const uchar* t = target.ptr<uchar>(p.y + dy) + p.x - r;
    for (int i = 0; i < side; ++i)
    {
      const int vt = t[i];
      sum_t += vt;
      sum_tt += vt * vt;
      sum_pt += patch[i] * vt;
    }
  }
  const long long n = side * side;
  const double covariance = static_cast<double>(n * sum_pt - patch_sum * sum_t);
  const double variance_p = static_cast<double>(n * patch_square_sum - static_cast<long long>(patch_sum) * patch_sum);
  const double variance_t = static_cast<double>(n * sum_tt - sum_t * sum_t);
  if (!(variance_p > 0.0) || !(variance_t > 0.0))
    return 2.0;
  return 1.0 - covariance / std::sqrt(variance_p * variance_t);
}

}  // namespace

double SubpixelRefiner::cost(const cv::Mat& target, const cv::Point& p, PatchCost patch_cost) const
{
  if (patch_cost == PatchCost::Ncc)
    return nccCost(patch_.data(), patch_sum_, patch_square_sum_, target, p, params_.patch_radius_px);
  switch (params_.patch_radius_px)
  {
    case 2:
      return zeroMeanSsd<2>(patch_.data(), patch_sum_, target, p, 2);
    case 3:
      return zeroMeanSsd<3>(patch_.data(), patch_sum_, target, p, 3);
    case 4:
      return zeroMeanSsd<4>(patch_.data(), patch_sum_, target, p, 4);
    default:
      return zeroMeanSsd<0>(patch_.data(), patch_sum_, target, p, params_.patch_radius_px);
  }
}

cv::Point2f SubpixelRefiner::selfFitBias(PatchCost patch_cost) const
{
  double cost[9];
  for (int i = 0; i < 9; ++i)
    cost[i] = this->cost(anchor_image_, cv::Point(anchor_point_.x + i % 3 - 1, anchor_point_.y + i / 3 - 1), patch_cost);
  return cv::Point2f(static_cast<float>(parabolaVertex(cost[3], cost[4], cost[5])),
                     static_cast<float>(parabolaVertex(cost[1], cost[4], cost[7])));
}

bool SubpixelRefiner::setAnchor(const cv::Mat& image, const cv::Point& point)
{
  bias_ = cv::Point2f(0.0f, 0.0f);
  ncc_bias_known_ = false;
  valid_ = inside(image, point, params_.patch_radius_px + 1);
  if (!valid_)
    return false;
  anchor_image_ = image;
  anchor_point_ = point;
  const int r = params_.patch_radius_px;
  patch_.resize((2 * r + 1) * (2 * r + 1));
  patch_sum_ = 0;
  patch_square_sum_ = 0;
  auto out = patch_.begin();
  for (int dy = -r; dy <= r; ++dy)
  {
    const uchar* row = image.ptr<uchar>(point.y + dy) + point.x - r;
    for (int i = 0; i < 2 * r + 1; ++i, ++out)
    {
      *out = row[i];
      patch_sum_ += row[i];
      patch_square_sum_ += row[i] * row[i];
    }
  }
  // The parabola through an asymmetric cost has its vertex off the minimum even when the match
  // is exact: fitted to the patch against itself, the vertex is that bias. Subtracting it from
  // every fit makes an exact match exact (the same stereo pair twice gives zero motion) and
  // removes the first-order part of the error for small shifts. Each cost has its own bias; the
  // Ncc one is only fitted when a target needs it.
  bias_ = selfFitBias(PatchCost::ZeroMeanSsd);
  return true;
}

bool SubpixelRefiner::refine(const cv::Mat& target, const cv::Point& start, cv::Point2f& refined,
                             PatchCost patch_cost) const
{
  refined = cv::Point2f(static_cast<float>(start.x), static_cast<float>(start.y));
  const int r = params_.patch_radius_px;
  if (!valid_ || !inside(target, start, r + 1 + params_.max_shift_px))
    return false;

  cv::Point centre = start;
  std::array<double, 9> cost{};
  std::array<bool, 9> known{};  // cost[i] carried over from the last 3x3 neighbourhood
  for (int shift = 0;; ++shift)
  {
    // Every cost of the block first, then its minimum. (Compared while they were filled in, the
    // neighbours left of and above the start met the centre's cost before it was computed, 0, so
    // the descent could never start towards them: the fit was clamped at the start, biased to +x
    // and +y, until 2026-12-24.)
    for (int i = 0; i < 9; ++i)
    {
      if (!known[i])
        cost[i] = this->cost(target, cv::Point(centre.x + i % 3 - 1, centre.y + i / 3 - 1), patch_cost);
    }
    int best = 4;
    for (int i = 0; i < 9; ++i)
    {
      if (cost[i] < cost[best])
        best = i;
    }
    if (best == 4)
      break;
    if (shift == params_.max_shift_px)
      return false;  // still sliding: no clear minimum near the matched corner
    // Moving the centre by (sx, sy) keeps the costs of the neighbours the two 3x3 blocks share.
    const int sx = best % 3 - 1;
    const int sy = best / 3 - 1;
    const std::array<double, 9> last = cost;
    for (int i = 0; i < 9; ++i)
    {
      const int x = i % 3 + sx;
      const int y = i / 3 + sy;
      known[i] = x >= 0 && x < 3 && y >= 0 && y < 3;
      if (known[i])
        cost[i] = last[3 * y + x];
    }
    centre += cv::Point(sx, sy);
  }
  if (!(cost[3] - 2.0 * cost[4] + cost[5] > 0.0) && !(cost[1] - 2.0 * cost[4] + cost[7] > 0.0))
    return false;  // flat patch: no minimum to refine
  if (patch_cost == PatchCost::Ncc && !ncc_bias_known_)
  {
    ncc_bias_ = selfFitBias(PatchCost::Ncc);
    ncc_bias_known_ = true;
  }
  const cv::Point2f& bias = patch_cost == PatchCost::Ncc ? ncc_bias_ : bias_;
  refined.x = static_cast<float>(centre.x + parabolaVertex(cost[3], cost[4], cost[5]) - bias.x);
  refined.y = static_cast<float>(centre.y + parabolaVertex(cost[1], cost[4], cost[7]) - bias.y);
  return true;
}

bool refineMatch(const cv::Mat& anchor, const cv::Point& anchor_point, const cv::Mat& target, const cv::Point& start,
                 const RefinementParams& params, cv::Point2f& refined, PatchCost patch_cost)
{
  SubpixelRefiner refiner(params);
  refined = cv::Point2f(static_cast<float>(start.x), static_cast<float>(start.y));
  return refiner.setAnchor(anchor, anchor_point) && refiner.refine(target, start, refined, patch_cost);
}

cv::Mat scaledPatch(const cv::Mat& patch, double scale)
{
  if (scale == 1.0 || !(scale > 0.0) || !std::isfinite(scale))
    return patch;
  // Pixel p of the result shows the patch at centre + (p - centre) / scale.
  const double to_patch = 1.0 / scale;
  const double cx = (patch.cols - 1) / 2.0;
  const double cy = (patch.rows - 1) / 2.0;
  const cv::Matx23d result_to_patch(to_patch, 0.0, cx * (1.0 - to_patch), 0.0, to_patch, cy * (1.0 - to_patch));
  cv::Mat scaled;
  cv::warpAffine(patch, scaled, result_to_patch, patch.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  return scaled;
}

// Hand-written: cv::mean on the 7x7 patch took 12 times as long (0.62 against 0.05 ms for 2000
// patches, about the matches of one frame times four images) and rounds differently in the last
// bit; this runs for every match of every frame.
double patchBrightness(const cv::Mat& image, const cv::Point& centre, int radius)
{
  if (!inside(image, centre, radius))
    return -1.0;
  int sum = 0;
  for (int dy = -radius; dy <= radius; ++dy)
  {
    const uchar* row = image.ptr<uchar>(centre.y + dy) + centre.x - radius;
    for (int i = 0; i <= 2 * radius; ++i)
      sum += row[i];
  }
  return sum / static_cast<double>((2 * radius + 1) * (2 * radius + 1));
}

}  // namespace msd_vo
