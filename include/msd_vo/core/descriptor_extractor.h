#ifndef MSD_VO_CORE_DESCRIPTOR_EXTRACTOR_H
#define MSD_VO_CORE_DESCRIPTOR_EXTRACTOR_H

#include "msd_vo/core/msd_descriptor.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace msd_vo
{

/// @brief The descriptors the pipeline can use (parameter descriptor/type).
enum class DescriptorType
{
  Msd,    ///< "msd": Multi-Scale Descriptor (Sung & Chung 2013), float, L2
  GSurf,  ///< "gsurf": SURF layout from plain gradients via integral images, 64 floats, L2
  Surf,   ///< "surf": upright SURF (Haar wavelets, Gaussian weighting), 64 floats, L2
  Sift,   ///< "sift": OpenCV SIFT at the corners, fixed size, angle 0, 128 floats, L2
  Orb     ///< "orb": OpenCV ORB (rBRIEF) at the corners, angle 0, 32 bytes, Hamming
};

/// @brief The parameter value of @p type: "msd", "gsurf", "surf", "sift" or "orb".
std::string toString(DescriptorType type);

/**
 * @brief Whether this build has SIFT: OpenCV >= 4.4 has it in features2d; before that only
 *        opencv_contrib's xfeatures2d built with its non-free algorithms has it (Ubuntu 20.04's
 *        OpenCV 4.2 packages are not). CMake picks the source (MSD_VO_SIFT_SOURCE); whether
 *        xfeatures2d's SIFT works is asked of OpenCV once, at the first call.
 * @return empty when SIFT is available, otherwise a sentence saying why not and what to do
 */
std::string siftUnavailableReason();

/// @brief The descriptor types this build can make, in the order msd, gsurf, surf, sift, orb.
std::vector<DescriptorType> availableDescriptorTypes();

/**
 * @brief Inverse of toString().
 * @throws std::invalid_argument naming @p name and listing the valid names
 */
DescriptorType descriptorTypeFromString(const std::string& name);

/// @brief Parameters of the descriptor stage (section "descriptor").
struct DescriptorParams
{
  /// @brief The paper's s1, s2, s3: 9, 15, 25 px (a function: see MsdParams::defaultPatchSizes()).
  static std::vector<int> defaultPatchSizes()
  {
    return MsdParams::defaultPatchSizes();
  }

  std::string type = "msd";                             ///< descriptor/type: msd, gsurf, surf, sift, orb
  std::vector<int> patch_sizes = defaultPatchSizes();  ///< MSD: square patch side per scale [px], odd, >= 3, ascending
  int sub_regions = 3;                                  ///< MSD: sub-regions per patch side [count] (3 -> 3x3)
  /// G-SURF, SURF, SIFT, ORB: side of the one square patch [px], odd; the paper uses the same
  /// 25x25 patch as MSD's largest scale for all descriptors.
  int patch_size = 25;

  /**
   * @brief Checks the type name, the MSD fields and patch_size (all of them, whichever type is chosen).
   * @return empty when valid, otherwise a sentence naming the parameter, e.g.
   *         "descriptor/type = x: must be one of msd, gsurf, surf, sift, orb"; "sift" is refused
   *         with siftUnavailableReason() in a build without SIFT
   */
  std::string validate() const;

  /// @brief The MSD part (patch_sizes, sub_regions) as MsdParams.
  MsdParams msdParams() const;

  /// @brief params.type as an enum; throws std::invalid_argument when not a valid name.
  DescriptorType parsedType() const
  {
    return descriptorTypeFromString(type);
  }

  /// @brief Scales the circle matcher's kd-tree key sums the descriptor over: MSD's patch count;
  ///        1 for the other descriptors, which are indexed whole. Throws like parsedType().
  int kdTreeScales() const
  {
    return parsedType() == DescriptorType::Msd ? static_cast<int>(patch_sizes.size()) : 1;
  }
};

/**
 * @brief One descriptor stage: holds what it precomputes for one image (integral images, the
 *        image itself) and describes keypoints of that image.
 *
 * An object serves one camera: setImage() once per frame, then describe(). Objects share no
 * mutable state, so the left and right extractor may run on two threads.
 */
class DescriptorExtractor
{
public:
  virtual ~DescriptorExtractor() = default;

  /// @brief Display name: "MSD-108" (MSD-<dimension>), "G-SURF", "SURF", "SIFT", "ORB".
  virtual std::string name() const = 0;

  /// @brief Columns of a descriptor row (floats for CV_32F, bytes for CV_8U).
  virtual int dimension() const = 0;

  /// @brief Element type of the descriptor matrix: CV_32F or CV_8U.
  virtual int descriptorType() const = 0;

  /// @brief Distance the matcher must use: cv::NORM_L2 (float) or cv::NORM_HAMMING (binary).
  virtual int normType() const = 0;

  /// @brief Keypoints must be at least this far [px] from every image edge to get a real descriptor.
  virtual int borderPx() const = 0;

  /**
   * @brief Prepares the descriptor for one image.
   * @param image 8-bit grey image (CV_8UC1); kept by reference by some extractors until the next call
   * @return false (and no image held: describe() then gives zero rows) when empty or not CV_8UC1
   */
  virtual bool setImage(const cv::Mat& image) = 0;

  /**
   * @brief Describes keypoints of the image given to setImage().
   *
   * Row i always belongs to keypoint i: a keypoint closer than borderPx() to an edge (or any
   * keypoint when no image is held) gets a row of zeros.
   * @param keypoints positions in image coordinates [px]
   * @param descriptors output, keypoints.size() x dimension(), descriptorType()
   */
  virtual void describe(const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const = 0;
};

/**
 * @brief Creates the extractor named by params.type.
 * @param params must be valid (params.validate() empty)
 * @throws std::invalid_argument with the validate() message otherwise
 */
std::unique_ptr<DescriptorExtractor> makeDescriptorExtractor(const DescriptorParams& params);

}  // namespace msd_vo

#endif  // MSD_VO_CORE_DESCRIPTOR_EXTRACTOR_H
