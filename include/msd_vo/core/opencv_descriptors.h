#ifndef MSD_VO_CORE_OPENCV_DESCRIPTORS_H
#define MSD_VO_CORE_OPENCV_DESCRIPTORS_H

#include "msd_vo/core/descriptor_extractor.h"

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief What the OpenCV descriptors (SIFT, ORB) share: the image kept by reference, the border,
 *        and handing OpenCV the corners inside the border as upright keypoints of one size at
 *        octave 0, each with class_id = its index among the given keypoints (OpenCV may drop or
 *        reorder them; class_id still names each result row's keypoint).
 *
 * describe() reuses buffers of the object: call it from one thread at a time (one object per camera).
 */
class OpenCvDescriptor : public DescriptorExtractor
{
public:
  int borderPx() const override
  {
    return border_px_;
  }
  /// @brief Keeps a reference to @p image (not a copy) until the next call.
  bool setImage(const cv::Mat& image) override;

  /// @brief The keypoint size passed to OpenCV [px].
  float keypointSize() const
  {
    return keypoint_size_;
  }

protected:
  OpenCvDescriptor(cv::Ptr<cv::Feature2D> feature, float keypoint_size, int border_px);

  /// Runs OpenCV's compute() on the keypoints inside the border; false when there is no image or
  /// no keypoint inside. Then raw() holds the rows and inside()[j].class_id names row j's keypoint.
  bool computeInside(const std::vector<cv::KeyPoint>& keypoints) const;
  const cv::Mat& raw() const
  {
    return raw_;
  }
  const std::vector<cv::KeyPoint>& inside() const
  {
    return inside_;
  }

private:
  cv::Ptr<cv::Feature2D> feature_;
  float keypoint_size_;
  int border_px_;
  cv::Mat image_;
  mutable std::vector<cv::KeyPoint> inside_;  // reused per call: the keypoints passed to OpenCV
  mutable cv::Mat raw_;
};

/**
 * @brief OpenCV's SIFT descriptor (cv::SIFT::compute) at the given corners: fixed size, angle 0.
 *
 * Window: OpenCV 4.6 describes a keypoint of size S (octave 0) on its 4 x 4 grid of histogram
 * cells, each 3 * S / 2 px wide (SIFT_DESCR_SCL_FCTR = 3 times the scale S / 2), so the grid is
 * 4 * 3 * S / 2 = 6 S px wide. S = patch_size / 6 (25 px: S = 4.17 px) makes the grid the same
 * 25 x 25 patch as MSD's largest scale. The trilinear interpolation lets samples up to half a cell
 * (3.1 px) outside the grid contribute, and SIFT works on the image smoothed to sigma 1.6
 * (cv::SIFT's base image); both are SIFT as OpenCV defines it.
 * Orientation: keypoint angle 0, which OpenCV treats as upright (no rotation); FAST's -1 would
 * mean a 1 degree rotation, so the angle is always overwritten.
 * The pyramid cv::SIFT builds for compute() has nOctaveLayers + 3 images of which only the first
 * (the base image) is read at octave 0 layer 0: nOctaveLayers = 1 keeps that extra work smallest
 * without changing the descriptor.
 * Rows: OpenCV returns 128 values scaled to 0..255 (norm about 512); each row is L2-normalised
 * here so distances are comparable with the other float descriptors (and the matcher's
 * row_weight means the same). Samples outside the image are skipped by OpenCV; keypoints closer
 * than borderPx() = patch_size / 2 + 1 (MSD's border) to an edge get a zero row.
 * Note: OpenCV computes the descriptors of one call with parallel_for_ (cv::setNumThreads; the
 * environment variable OPENCV_FOR_THREADS_NUM=1 makes it single-threaded).
 */
class SiftDescriptor : public OpenCvDescriptor
{
public:
  /// @param patch_size side of the descriptor grid [px], odd, >= 5
  /// @throws std::invalid_argument with siftUnavailableReason() in a build without SIFT
  explicit SiftDescriptor(int patch_size = 25);

  std::string name() const override
  {
    return "SIFT";
  }
  int dimension() const override
  {
    return 128;
  }
  int descriptorType() const override
  {
    return CV_32F;
  }
  int normType() const override
  {
    return cv::NORM_L2;
  }
  /// Rows L2-normalised; keypointSize() is patch_size / 6.
  void describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const override;
};

/**
 * @brief OpenCV's ORB descriptor (cv::ORB::compute) at the given corners: 256 bits, Hamming.
 *
 * Upright and single-scale, i.e. BRIEF-like: keypoint angle 0 (no steering), one pyramid level,
 * patchSize = patch_size (25 px, the paper's patch). With patchSize != 31 OpenCV does not use its
 * learnt 31 x 31 test pattern but a uniform random one drawn from a fixed seed inside the patch
 * (deterministic). ORB smooths the image with a 7 x 7 Gaussian (sigma 2) first.
 * Rows: 32 bytes (CV_8U), compared with cv::NORM_HAMMING. cv::ORB::compute drops keypoints within
 * edgeThreshold of the border and may reorder the rest; edgeThreshold = borderPx() =
 * patch_size / 2 + 1 (MSD's border) and each row is mapped back to its keypoint through
 * KeyPoint::class_id, so row i belongs to keypoint i and a dropped or border keypoint gets a zero
 * row (all bits 0).
 */
class OrbDescriptor : public OpenCvDescriptor
{
public:
  /// @param patch_size side of the BRIEF test patch [px], odd, >= 5
  explicit OrbDescriptor(int patch_size = 25);

  std::string name() const override
  {
    return "ORB";
  }
  int dimension() const override
  {
    return 32;
  }
  int descriptorType() const override
  {
    return CV_8U;
  }
  int normType() const override
  {
    return cv::NORM_HAMMING;
  }
  void describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const override;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_OPENCV_DESCRIPTORS_H
