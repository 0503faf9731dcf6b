#ifndef MSD_VO_CORE_BUCKETING_H
#define MSD_VO_CORE_BUCKETING_H

#include "msd_vo/core/circle_matcher.h"

#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Spreads the circular matches over the image (the paper's bucketing step).
struct BucketingParams
{
  int bucket_width_px = 50;   ///< block width in the current left image [px]
  int bucket_height_px = 50;  ///< block height [px]
  int max_per_bucket = 2;     ///< quads kept per block, the most similar first (0 = keep all)

  /// @return empty when consistent, otherwise what to change.
  std::string validate() const;
};

/**
 * @brief Keeps at most max_per_bucket quads per image block of the current left image.
 * @param quads circular matches (not modified)
 * @param left_cur current left features (positions of quad.left_cur)
 * @param image_size size of the current left image [px]
 * @param selected output: the kept quads, ordered by block then by similarity
 */
void selectBuckets(const std::vector<QuadMatch>& quads, const ImageFeatures& left_cur, const cv::Size& image_size,
                   const BucketingParams& params, std::vector<QuadMatch>& selected);

}  // namespace msd_vo

#endif  // MSD_VO_CORE_BUCKETING_H
