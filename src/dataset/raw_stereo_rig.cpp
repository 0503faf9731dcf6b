#include "msd_vo/dataset/raw_stereo_rig.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace msd_vo
{
namespace
{

constexpr double kPi = 3.14159265358979323846;
constexpr int kMarginPx = 2;  // rendered beyond the outermost sample: room for the bicubic neighbours

bool inside(float x, float y, const cv::Size& size)
{
  return x >= 0.0F && y >= 0.0F && x <= static_cast<float>(size.width - 1) && y <= static_cast<float>(size.height - 1);
}

double fractionInside(const cv::Mat& map_x, const cv::Mat& map_y, const cv::Size& bounds)
{
  std::size_t count = 0;
  for (int v = 0; v < map_x.rows; ++v)
  {
    for (int u = 0; u < map_x.cols; ++u)
    {
      count += inside(map_x.at<float>(v, u), map_y.at<float>(v, u), bounds) ? 1 : 0;
    }
  }
  return static_cast<double>(count) / static_cast<double>(map_x.total());
}

}  // namespace

std::string RawCameraParams::validate() const
{
  std::ostringstream why;
  if (!(focal_scale > 0.0 && focal_scale <= 1.0))
  {
    why << "raw focal_scale must be in (0, 1] (got " << focal_scale << ")";
  }
  else if (!(max_render_scale >= 1.0 && max_render_scale <= 4.0))
  {
    why << "raw max_render_scale must be in [1, 4] (got " << max_render_scale << ")";
  }
  for (int i = 0; i < 2 && why.str().empty(); ++i)
  {
    const std::array<double, 5>& d = distortion[static_cast<std::size_t>(i)];
    const bool finite = std::all_of(d.begin(), d.end(), [](double x) { return std::isfinite(x); }) &&
                        std::all_of(rotation_deg[static_cast<std::size_t>(i)].begin(),
                                    rotation_deg[static_cast<std::size_t>(i)].end(),
                                    [](double x) { return std::isfinite(x) && std::abs(x) <= 10.0; }) &&
                        std::all_of(principal_offset[static_cast<std::size_t>(i)].begin(),
                                    principal_offset[static_cast<std::size_t>(i)].end(),
                                    [](double x) { return std::isfinite(x) && std::abs(x) <= 100.0; });
    if (!finite)
    {
      why << "raw camera " << i << ": distortion, rotation (|.| <= 10 deg) and principal offset (|.| <= 100 px) "
          << "must be finite";
    }
    // r_d = r (1 + k1 r^2 + k2 r^4 + k3 r^6) must grow with r, or the inverse (undistortPoints) is not unique.
    else if (d[4] == 0.0 && d[0] < 0.0 && !(d[1] > 9.0 * d[0] * d[0] / 20.0))
    {
      why << "raw camera " << i << ": k2 = " << d[1] << " must be > (3 k1)^2 / 20 = " << 9.0 * d[0] * d[0] / 20.0
          << " with k1 = " << d[0] << ", or the lens model folds over at the image corners";
    }
  }
  return why.str();
}

RawStereoRig::RawStereoRig(const StereoCamera& camera, cv::Size size, const RawCameraParams& params) : size_(size)
{
  std::string why = params.validate();
  if (why.empty())
  {
    why = camera.validate();
  }
  if (why.empty() && (size.width < 16 || size.height < 16))
  {
    why = "image size must be at least 16x16 px";
  }
  if (!why.empty())
  {
    throw std::invalid_argument("raw stereo rig: " + why);
  }

  // The raw pixels, centres at integer coordinates (OpenCV's and the renderer's convention).
  std::vector<cv::Point2d> raw_pixels;
  raw_pixels.reserve(static_cast<std::size_t>(size.area()));
  for (int v = 0; v < size.height; ++v)
  {
    for (int u = 0; u < size.width; ++u)
    {
      raw_pixels.emplace_back(u, v);
    }
  }
  const double centre_x = 0.5 * (size.width - 1);
  const double centre_y = 0.5 * (size.height - 1);
  const double s = params.max_render_scale;

  for (int i = 0; i < 2; ++i)
  {
    Camera& c = cameras_[static_cast<std::size_t>(i)];
    const std::size_t k = static_cast<std::size_t>(i);
    CameraInfoCalibration& info = c.calibration;
    info.camera_name = "image_" + std::to_string(i);
    info.width = size.width;
    info.height = size.height;
    const double fx = params.focal_scale * camera.fx;
    const double fy = params.focal_scale * camera.fy;
    const double cx = centre_x + params.focal_scale * (camera.cx - centre_x) + params.principal_offset[k][0];
    const double cy = centre_y + params.focal_scale * (camera.cy - centre_y) + params.principal_offset[k][1];
    info.K = { fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0 };
    info.distortion_model = "plumb_bob";
    info.D.assign(params.distortion[k].begin(), params.distortion[k].end());
    cv::Mat rotation;
    const cv::Vec3d rotation_vector(params.rotation_deg[k][0] * kPi / 180.0, params.rotation_deg[k][1] * kPi / 180.0,
                                    params.rotation_deg[k][2] * kPi / 180.0);
    cv::Rodrigues(rotation_vector, rotation);
    for (int r = 0; r < 3; ++r)
    {
      for (int col = 0; col < 3; ++col)
      {
        info.R[static_cast<std::size_t>(3 * r + col)] = rotation.at<double>(r, col);
      }
    }
    const double tx = i == 0 ? 0.0 : -camera.fx * camera.baseline;
    info.P = { camera.fx, 0.0, camera.cx, tx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 0.0, 1.0, 0.0 };

    const cv::Matx33d K(info.K.data());
    const cv::Matx33d R(info.R.data());
    const cv::Matx33d P(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
    // Where each raw pixel lies in the rectified image. The default 5 iterations of the inverse
    // distortion are not enough at the corners of a wide-angle lens: iterate to 1e-9 px.
    std::vector<cv::Point2d> rectified;
    cv::undistortPoints(raw_pixels, rectified, K, info.D, R, P,
                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-9));

    double min_x = std::numeric_limits<double>::infinity();
    double min_y = min_x;
    double max_x = -min_x;
    double max_y = -min_x;
    for (const cv::Point2d& p : rectified)
    {
      if (std::isfinite(p.x) && std::isfinite(p.y))
      {
        min_x = std::min(min_x, p.x);
        max_x = std::max(max_x, p.x);
        min_y = std::min(min_y, p.y);
        max_y = std::max(max_y, p.y);
      }
    }
    if (!(min_x <= max_x && min_y <= max_y))
    {
      throw std::invalid_argument("raw stereo rig: the raw camera " + std::to_string(i) + " sees nothing");
    }
    const auto clampTo = [](double value, double lo, double hi) { return std::min(std::max(value, lo), hi); };
    const int x0 = static_cast<int>(
        clampTo(std::floor(min_x) - kMarginPx, -0.5 * (s - 1.0) * size.width, 0.5 * (s - 1.0) * size.width));
    const int y0 = static_cast<int>(
        clampTo(std::floor(min_y) - kMarginPx, -0.5 * (s - 1.0) * size.height, 0.5 * (s - 1.0) * size.height));
    const int x1 = static_cast<int>(clampTo(std::ceil(max_x) + kMarginPx, x0 + 15.0, x0 + s * size.width - 1.0));
    const int y1 = static_cast<int>(clampTo(std::ceil(max_y) + kMarginPx, y0 + 15.0, y0 + s * size.height - 1.0));
    c.render_camera = camera;
    c.render_camera.cx = camera.cx - x0;
    c.render_camera.cy = camera.cy - y0;
    c.render_size = cv::Size(x1 - x0 + 1, y1 - y0 + 1);

    c.map_x.create(size, CV_32FC1);
    c.map_y.create(size, CV_32FC1);
    for (int v = 0; v < size.height; ++v)
    {
      for (int u = 0; u < size.width; ++u)
      {
        const cv::Point2d& p = rectified[static_cast<std::size_t>(v) * static_cast<std::size_t>(size.width) +
                                         static_cast<std::size_t>(u)];
        const bool finite = std::isfinite(p.x) && std::isfinite(p.y);
        c.map_x.at<float>(v, u) = finite ? static_cast<float>(p.x - x0) : -1.0F;
        c.map_y.at<float>(v, u) = finite ? static_cast<float>(p.y - y0) : -1.0F;
      }
    }
    c.raw_coverage = fractionInside(c.map_x, c.map_y, c.render_size);

    // What image_proc does with this calibration: for each rectified pixel, its raw position.
    cv::Mat rect_x;
    cv::Mat rect_y;
    cv::initUndistortRectifyMap(K, info.D, R, P, size, CV_32FC1, rect_x, rect_y);
    c.rectified_coverage = fractionInside(rect_x, rect_y, size);
  }
}

const RawStereoRig::Camera& RawStereoRig::at(int index) const
{
  if (index < 0 || index > 1)
  {
    throw std::out_of_range("raw stereo rig: camera " + std::to_string(index) + " (0 left, 1 right)");
  }
  return cameras_[static_cast<std::size_t>(index)];
}

const CameraInfoCalibration& RawStereoRig::calibration(int index) const
{
  return at(index).calibration;
}

const StereoCamera& RawStereoRig::renderCamera(int index) const
{
  return at(index).render_camera;
}

cv::Size RawStereoRig::renderSize(int index) const
{
  return at(index).render_size;
}

cv::Mat RawStereoRig::rawFromRendered(const cv::Mat& rendered, int index, int interpolation) const
{
  const Camera& c = at(index);
  if (rendered.size() != c.render_size || rendered.channels() != 1)
  {
    throw std::invalid_argument("raw stereo rig: the rendered view must be one channel of renderSize()");
  }
  // Bicubic by default: the raw pixel grid is about as fine as the rendered one, and bilinear
  // resampling blurred the raw images noticeably (the odometry on them, rectified, lost a quarter
  // of its accuracy).
  cv::Mat raw;
  cv::remap(rendered, raw, c.map_x, c.map_y, interpolation, cv::BORDER_CONSTANT, cv::Scalar(0));
  return raw;
}

double RawStereoRig::rawCoverage(int index) const
{
  return at(index).raw_coverage;
}

double RawStereoRig::rectifiedCoverage(int index) const
{
  return at(index).rectified_coverage;
}

}  // namespace msd_vo
