#include "msd_vo/core/opencv_descriptors.h"

#include "msd_vo/core/descriptor_extractor.h"

#if defined(MSD_VO_SIFT_XFEATURES2D)
#include <opencv2/xfeatures2d.hpp>
#endif

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace msd_vo
{

namespace
{

bool insideBorder(const cv::KeyPoint& keypoint, const cv::Size& size, int border)
{
  const int x = cvRound(keypoint.pt.x);
  const int y = cvRound(keypoint.pt.y);
  return x >= border && y >= border && x <= size.width - 1 - border && y <= size.height - 1 - border;
}

/// Keypoints inside the border, upright, at octave 0, with class_id = their index in @p keypoints.
void uprightInside(const std::vector<cv::KeyPoint>& keypoints, const cv::Size& size, int border, float keypoint_size,
                   std::vector<cv::KeyPoint>& inside)
{
  inside.clear();
  for (std::size_t i = 0; i < keypoints.size(); ++i)
  {
    if (!insideBorder(keypoints[i], size, border))
      continue;
    const cv::Point2f pixel(static_cast<float>(cvRound(keypoints[i].pt.x)),
                            static_cast<float>(cvRound(keypoints[i].pt.y)));
    inside.emplace_back(pixel, keypoint_size, 0.0f, keypoints[i].response, 0, static_cast<int>(i));
  }
}

}  // namespace

OpenCvDescriptor::OpenCvDescriptor(cv::Ptr<cv::Feature2D> feature, float keypoint_size, int border_px)
  : feature_(std::move(feature)), keypoint_size_(keypoint_size), border_px_(border_px)
{
}

bool OpenCvDescriptor::setImage(const cv::Mat& image)
{
  if (image.empty() || image.type() != CV_8UC1)
  {
    image_.release();
    return false;
  }
  image_ = image;
  return true;
}

bool OpenCvDescriptor::computeInside(const std::vector<cv::KeyPoint>& keypoints) const
{
  if (image_.empty() || keypoints.empty())
    return false;
  // The keypoints are at whole pixels, as for the other descriptors (the pipeline's corners are).
  uprightInside(keypoints, image_.size(), border_px_, keypoint_size_, inside_);
  if (inside_.empty())
    return false;
  feature_->compute(image_, inside_, raw_);
  return true;
}

std::string siftUnavailableReason()
{
#if defined(MSD_VO_SIFT_FEATURES2D)
  return "";
#elif defined(MSD_VO_SIFT_XFEATURES2D)
  // Before 4.3, xfeatures2d's SIFT is one of the non-free algorithms: a build without
  // OPENCV_ENABLE_NONFREE (the distributions' packages) has the class, but create() throws.
  static const std::string reason = []() -> std::string {
    try
    {
      cv::xfeatures2d::SIFT::create(0, 1);
      return "";
    }
    catch (const cv::Exception&)
    {
      return "this msd_vo was built with OpenCV " CV_VERSION ", whose xfeatures2d module was built without its "
             "non-free algorithms (OPENCV_ENABLE_NONFREE), SIFT among them; use msd, gsurf, surf or orb";
    }
  }();
  return reason;
#elif defined(MSD_VO_SIFT_DISABLED)
  return "this msd_vo was built without SIFT on purpose (CMake option MSD_VO_WITHOUT_SIFT=ON); "
         "use msd, gsurf, surf or orb";
#else
  return "this msd_vo was built with OpenCV " CV_VERSION ", which has SIFT only from 4.4 on or in "
         "opencv_contrib's xfeatures2d module built with its non-free algorithms (then rebuild msd_vo); "
         "use msd, gsurf, surf or orb";
#endif
}

namespace
{

// cv::SIFT::create(nfeatures, nOctaveLayers): 1 layer keeps the unused pyramid smallest (see the header).
cv::Ptr<cv::Feature2D> makeSift()
{
#if defined(MSD_VO_SIFT_FEATURES2D)
  return cv::SIFT::create(0, 1);
#elif defined(MSD_VO_SIFT_XFEATURES2D)
  if (!siftUnavailableReason().empty())
    throw std::invalid_argument("descriptor/type = sift: " + siftUnavailableReason());
  return cv::xfeatures2d::SIFT::create(0, 1);
#else
  throw std::invalid_argument("descriptor/type = sift: " + siftUnavailableReason());
#endif
}

}  // namespace

SiftDescriptor::SiftDescriptor(int patch_size)
  : OpenCvDescriptor(makeSift(), patch_size / 6.0f, patch_size / 2 + 1)
{
}

void SiftDescriptor::describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const
{
  const int dims = dimension();
  descriptors.create(static_cast<int>(keypoints.size()), dims, CV_32F);
  descriptors.setTo(0.0f);
  if (!computeInside(keypoints))
    return;
  const cv::Mat& raw = this->raw();
  CV_Assert(raw.type() == CV_32F && raw.rows == static_cast<int>(inside().size()));
  for (int j = 0; j < raw.rows; ++j)
  {
    const float* in = raw.ptr<float>(j);
    float* out = descriptors.ptr<float>(inside()[j].class_id);
    const double norm = cv::norm(raw.row(j), cv::NORM_L2);
    if (norm == 0.0)
      continue;
    const double inv_norm = 1.0 / norm;
    for (int k = 0; k < dims; ++k)
      out[k] = static_cast<float>(in[k] * inv_norm);
  }
}

// cv::ORB::create(nfeatures, scaleFactor, nlevels, edgeThreshold, firstLevel, WTA_K, scoreType,
// patchSize, fastThreshold): nfeatures, scaleFactor, fastThreshold and the score type only matter
// for detection. The keypoint size is the patch.
OrbDescriptor::OrbDescriptor(int patch_size)
  : OpenCvDescriptor(cv::ORB::create(500, 1.2f, 1, patch_size / 2 + 1, 0, 2, cv::ORB::HARRIS_SCORE, patch_size, 20),
                     static_cast<float>(patch_size), patch_size / 2 + 1)
{
}

void OrbDescriptor::describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const
{
  descriptors.create(static_cast<int>(keypoints.size()), dimension(), CV_8U);
  descriptors.setTo(0);
  // compute() filters and may reorder the keypoints; class_id still names each survivor's row.
  if (!computeInside(keypoints) || raw().empty())
    return;
  const cv::Mat& raw = this->raw();
  CV_Assert(raw.type() == CV_8U && raw.cols == dimension() && raw.rows == static_cast<int>(inside().size()));
  for (int j = 0; j < raw.rows; ++j)
    raw.row(j).copyTo(descriptors.row(inside()[j].class_id));
}

}  // namespace msd_vo
