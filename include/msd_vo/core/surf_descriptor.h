#ifndef MSD_VO_CORE_SURF_DESCRIPTOR_H
#define MSD_VO_CORE_SURF_DESCRIPTOR_H

#include "msd_vo/core/descriptor_extractor.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Upright SURF (Bay et al. 2008; as in OpenSURF, which the paper used) at a fixed scale.
 *
 * Hand-written: OpenCV's SURF lives in the non-free xfeatures2d module, which Debian's OpenCV
 * does not ship.
 *
 * With the patch side p (descriptor/patch_size, 25 px by default, the same patch as MSD's
 * largest scale) the SURF scale is s = p / 20, so that SURF's 20s x 20s window is the patch.
 * - Samples: a 20 x 20 grid with spacing s, at offsets a_k = (k - 9.5) s, k = 0..19, from the
 *   keypoint (pt rounded to the nearest pixel) along x and y.
 * - Haar wavelets of side h = 2 max(1, round(s)) px (SURF's 2s, rounded to an even integer so
 *   the two halves are whole pixels; 25 px: s = 1.25, h = 2). A wavelet of even side is centred on
 *   a pixel corner: sample k uses the corner nearest to keypoint + a_k, i.e. column offset
 *   o_k = round(a_k + 1/2) (cvRound) with the left half on columns [o_k - h/2, o_k) and the right
 *   half on [o_k, o_k + h/2) (rows likewise). dx = sum(right half) - sum(left half) over the h rows
 *   [o_l - h/2, o_l + h/2); dy = sum(lower half) - sum(upper half) over the h columns. Each half
 *   sum is 4 look-ups in an integral image of the intensity (cv::integral, int32). For 25 px the
 *   wavelets cover exactly the 25 x 25 patch (offsets -12..12).
 * - Weights: a Gaussian of sigma 3.3 s centred on the keypoint, evaluated at (a_k, a_l).
 * - 4 x 4 sub-regions of 5 x 5 samples each contribute the weighted (Σdx, Σdy, Σ|dx|, Σ|dy|):
 *   64 floats, index = (row * 4 + col) * 4 + component (row along y, top first), L2-normalised;
 *   a flat patch gives the zero vector.
 * Not done (as in upright SURF at a known scale): no orientation, no scale-space detection, no
 * interpolation between pixels (samples are taken at whole pixels as in OpenSURF).
 *
 * Keypoints closer than borderPx() = max(p / 2 + 1, wavelet reach) to an edge get a zero row; the
 * p / 2 + 1 is MSD's border, so the detector keeps the same corners for every descriptor.
 */
class SurfDescriptor : public DescriptorExtractor
{
public:
  static constexpr int kGrid = 20;        ///< samples per window side [count]
  static constexpr int kSubRegions = 4;   ///< sub-regions per window side [count]
  static constexpr double kSigma = 3.3;   ///< Gaussian weight sigma [s]

  /// @param patch_size side of the SURF window [px], odd, >= 5
  explicit SurfDescriptor(int patch_size = 25);

  std::string name() const override
  {
    return "SURF";
  }
  int dimension() const override
  {
    return kSubRegions * kSubRegions * 4;
  }
  int descriptorType() const override
  {
    return CV_32F;
  }
  int normType() const override
  {
    return cv::NORM_L2;
  }
  int borderPx() const override
  {
    return border_px_;
  }
  bool setImage(const cv::Mat& image) override;
  void describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const override;

  /// @brief The SURF scale s = patch_size / 20 [px per sample].
  double scale() const
  {
    return scale_;
  }
  /// @brief Side h of the Haar wavelets [px], even.
  int haarSize() const
  {
    return haar_;
  }
  /// @brief Offsets o_k (k = 0..19) of the wavelet centres from the keypoint [px] (corner convention above).
  const std::vector<int>& sampleOffsets() const
  {
    return offsets_;
  }

private:
  double scale_ = 1.25;
  int haar_ = 2;
  int border_px_ = 13;
  std::vector<int> offsets_;
  cv::Mat weights_;
  cv::Mat integral_;  ///< (rows + 1) x (cols + 1) int32: entry (y, x) sums I over [0, x) x [0, y)
  cv::Size image_size_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_SURF_DESCRIPTOR_H
