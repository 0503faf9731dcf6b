#include "msd_vo/eval/trajectory_plot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace msd_vo
{
namespace
{
const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kFrame(120, 120, 120);
const cv::Scalar kText(20, 20, 20);
const cv::Scalar kGroundTruthColour(40, 40, 40);
const cv::Scalar kEstimateColour(30, 60, 225);
const cv::Scalar kStartColour(40, 170, 40);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
// cv::polylines takes fixed-point coordinates: 4 fractional bits keep sub-pixel positions, so
// small wiggles of the path survive the rounding to the pixel grid.
constexpr int kShift = 4;
constexpr double kSubPixel = 1 << kShift;

/// Maps metric x-z coordinates to pixels: x to the right, z up, one scale for both axes.
struct TopViewMapping
{
  double scale = 1.0;  // [px/m]
  double x0 = 0.0;     // x at the left edge of the plot area [m]
  double z0 = 0.0;     // z at the bottom edge of the plot area [m]
  cv::Rect area;

  cv::Point2d toPixel(double x, double z) const
  {
    return { area.x + (x - x0) * scale, area.y + area.height - (z - z0) * scale };
  }
};

std::vector<cv::Point> toFixedPoint(const std::vector<Eigen::Isometry3d>& poses, const TopViewMapping& mapping)
{
  std::vector<cv::Point> points;
  points.reserve(poses.size());
  for (const Eigen::Isometry3d& pose : poses)
  {
    const cv::Point2d pixel = mapping.toPixel(pose.translation().x(), pose.translation().z());
    points.emplace_back(static_cast<int>(std::lround(pixel.x * kSubPixel)),
                        static_cast<int>(std::lround(pixel.y * kSubPixel)));
  }
  return points;
}

void putText(cv::Mat& image, const std::string& text, cv::Point origin, double scale, int thickness = 1)
{
  cv::putText(image, text, origin, kFont, scale, kText, thickness, cv::LINE_AA);
}

cv::Size textSize(const std::string& text, double scale, int thickness = 1)
{
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}
}  // namespace

double niceStep(double span, double target_lines)
{
  const double raw = span / target_lines;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double fraction = raw / magnitude;
  if (fraction < 1.5)
  {
    return magnitude;
  }
  if (fraction < 3.5)
  {
    return 2.0 * magnitude;
  }
  if (fraction < 7.5)
  {
    return 5.0 * magnitude;
  }
  return 10.0 * magnitude;
}

std::string formatTick(double value, double step)
{
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::fabs(value) < 1e-6 * step)
  {
    value = 0.0;  // no "-0"
  }
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

cv::Mat plotTrajectoryTopView(const std::vector<Eigen::Isometry3d>& ground_truth,
                              const std::vector<Eigen::Isometry3d>& estimate, const TrajectoryPlotParams& params)
{
  if (ground_truth.empty() && estimate.empty())
  {
    throw std::runtime_error("trajectory plot: no poses to draw");
  }
  if (params.width < 200 || params.height < 200)
  {
    throw std::runtime_error("trajectory plot: image size must be at least 200 x 200 px, got " +
                             std::to_string(params.width) + " x " + std::to_string(params.height));
  }
  cv::Mat image(params.height, params.width, CV_8UC3, kBackground);

  const double title_scale = 0.7;
  const double subtitle_scale = 0.55;
  const double label_scale = 0.45;
  int top = 16;
  if (!params.title.empty())
  {
    top += textSize(params.title, title_scale, 2).height;
    putText(image, params.title, { 12, top }, title_scale, 2);
    top += 10;
  }
  if (!params.subtitle.empty())
  {
    top += textSize(params.subtitle, subtitle_scale).height;
    putText(image, params.subtitle, { 12, top }, subtitle_scale);
    top += 10;
  }
  top += 24;  // room for the "z [m]" axis name
  const int left = 75;
  const int right = 20;
  const int bottom = 45;
  const cv::Rect area(left, top, params.width - left - right, params.height - top - bottom);
  if (area.width < 50 || area.height < 50)
  {
    throw std::runtime_error("trajectory plot: image too small for the title and axes");
  }

  double x_min = std::numeric_limits<double>::infinity();
  double x_max = -x_min;
  double z_min = x_min;
  double z_max = -x_min;
  for (const auto* poses : { &ground_truth, &estimate })
  {
    for (const Eigen::Isometry3d& pose : *poses)
    {
      x_min = std::min(x_min, pose.translation().x());
      x_max = std::max(x_max, pose.translation().x());
      z_min = std::min(z_min, pose.translation().z());
      z_max = std::max(z_max, pose.translation().z());
    }
  }
  if (!std::isfinite(x_min + x_max + z_min + z_max))
  {
    throw std::runtime_error("trajectory plot: a position is not finite");
  }
  // 6 % margin on each side of the data; a trajectory standing still gets a 1 m wide view.
  const double x_range = 1.12 * (x_max - x_min);
  const double z_range = 1.12 * (z_max - z_min);
  TopViewMapping mapping;
  mapping.area = area;
  mapping.scale = std::max(x_range, z_range) < 1e-6 ?
                      std::min(area.width, area.height) / 1.0 :
                      std::min(area.width / std::max(x_range, 1e-9), area.height / std::max(z_range, 1e-9));
  const double x_span = area.width / mapping.scale;
  const double z_span = area.height / mapping.scale;
  mapping.x0 = 0.5 * (x_min + x_max) - 0.5 * x_span;
  mapping.z0 = 0.5 * (z_min + z_max) - 0.5 * z_span;

  // Grid and tick labels: one step for both axes, as the scale is shared.
  const double step = niceStep(std::max(x_span, z_span), 8.0);
  // Integer multiples of the step: no rounding drift accumulates along the axis.
  for (long k = std::lround(std::ceil(mapping.x0 / step)); k * step <= mapping.x0 + x_span; ++k)
  {
    const double x = static_cast<double>(k) * step;
    const int u = static_cast<int>(std::lround(mapping.toPixel(x, 0.0).x));
    cv::line(image, { u, area.y }, { u, area.y + area.height }, kGrid, 1);
    const std::string label = formatTick(x, step);
    const cv::Size size = textSize(label, label_scale);
    putText(image, label, { u - size.width / 2, area.y + area.height + 8 + size.height }, label_scale);
  }
  for (long k = std::lround(std::ceil(mapping.z0 / step)); k * step <= mapping.z0 + z_span; ++k)
  {
    const double z = static_cast<double>(k) * step;
    const int v = static_cast<int>(std::lround(mapping.toPixel(0.0, z).y));
    cv::line(image, { area.x, v }, { area.x + area.width, v }, kGrid, 1);
    const std::string label = formatTick(z, step);
    const cv::Size size = textSize(label, label_scale);
    putText(image, label, { area.x - 8 - size.width, v + size.height / 2 }, label_scale);
  }
  cv::rectangle(image, area, kFrame, 1);
  {
    const std::string x_name = "x [m]";
    const cv::Size size = textSize(x_name, label_scale);
    putText(image, x_name, { area.x + area.width - size.width, params.height - 6 }, label_scale);
    putText(image, "z [m]", { 6, area.y - 6 }, label_scale);
  }

  // Trajectories: the ground truth first and one pixel wider, so where the two overlap the
  // estimate runs on top of it and both stay visible.
  struct Curve
  {
    const std::vector<Eigen::Isometry3d>* poses;
    cv::Scalar colour;
    std::string label;
    int thickness;
  };
  std::vector<Curve> curves;
  if (!ground_truth.empty())
  {
    curves.push_back({ &ground_truth, kGroundTruthColour, params.ground_truth_label, params.line_thickness + 1 });
  }
  if (!estimate.empty())
  {
    curves.push_back({ &estimate, kEstimateColour, params.estimate_label, params.line_thickness });
  }
  cv::Mat plot_area = image(area);
  TopViewMapping area_mapping = mapping;
  area_mapping.area = cv::Rect(0, 0, area.width, area.height);
  for (const Curve& curve : curves)
  {
    const std::vector<cv::Point> points = toFixedPoint(*curve.poses, area_mapping);
    cv::polylines(plot_area, points, false, curve.colour, curve.thickness, cv::LINE_AA, kShift);
  }
  const Eigen::Isometry3d& start = ground_truth.empty() ? estimate.front() : ground_truth.front();
  const cv::Point2d start_pixel = mapping.toPixel(start.translation().x(), start.translation().z());
  const cv::Point start_point(static_cast<int>(std::lround(start_pixel.x)),
                              static_cast<int>(std::lround(start_pixel.y)));
  cv::circle(image, start_point, 7, kStartColour, cv::FILLED, cv::LINE_AA);
  cv::circle(image, start_point, 7, kText, 1, cv::LINE_AA);

  // Legend in the plot corner that covers the fewest trajectory points.
  struct Entry
  {
    std::string label;
    cv::Scalar colour;
    int thickness;  // 0 for the marker
  };
  std::vector<Entry> entries;
  for (const Curve& curve : curves)
  {
    entries.push_back({ curve.label, curve.colour, curve.thickness });
  }
  entries.push_back({ "start", kStartColour, 0 });
  int legend_width = 0;
  for (const Entry& entry : entries)
  {
    legend_width = std::max(legend_width, textSize(entry.label, 0.5).width);
  }
  const int row_height = 22;
  const cv::Size legend_size(legend_width + 60, static_cast<int>(entries.size()) * row_height + 10);
  const int pad = 10;
  const std::array<cv::Point, 4> corners = { cv::Point(area.x + pad, area.y + pad),
                                             cv::Point(area.x + area.width - pad - legend_size.width, area.y + pad),
                                             cv::Point(area.x + pad, area.y + area.height - pad - legend_size.height),
                                             cv::Point(area.x + area.width - pad - legend_size.width,
                                                       area.y + area.height - pad - legend_size.height) };
  std::size_t best_corner = 0;
  std::size_t best_count = std::numeric_limits<std::size_t>::max();
  for (std::size_t c = 0; c < corners.size(); ++c)
  {
    const cv::Rect box(corners[c], legend_size);
    std::size_t count = 0;
    for (const Curve& curve : curves)
    {
      for (const Eigen::Isometry3d& pose : *curve.poses)
      {
        const cv::Point2d pixel = mapping.toPixel(pose.translation().x(), pose.translation().z());
        count += box.contains(cv::Point(static_cast<int>(pixel.x), static_cast<int>(pixel.y))) ? 1 : 0;
      }
    }
    if (count < best_count)
    {
      best_count = count;
      best_corner = c;
    }
  }
  const cv::Rect legend(corners[best_corner], legend_size);
  cv::rectangle(image, legend, kBackground, cv::FILLED);
  cv::rectangle(image, legend, kFrame, 1);
  for (std::size_t k = 0; k < entries.size(); ++k)
  {
    const int y = legend.y + 5 + static_cast<int>(k) * row_height + row_height / 2;
    const cv::Point sample_left(legend.x + 10, y);
    const cv::Point sample_right(legend.x + 40, y);
    if (entries[k].thickness == 0)
    {
      cv::circle(image, (sample_left + sample_right) / 2, 7, entries[k].colour, cv::FILLED, cv::LINE_AA);
      cv::circle(image, (sample_left + sample_right) / 2, 7, kText, 1, cv::LINE_AA);
    }
    else
    {
      cv::line(image, sample_left, sample_right, entries[k].colour, entries[k].thickness + 1, cv::LINE_AA);
    }
    putText(image, entries[k].label, { legend.x + 50, y + 5 }, 0.5);
  }
  return image;
}

}  // namespace msd_vo
