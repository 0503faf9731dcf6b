#ifndef MSD_VO_CORE_SUBPIXEL_REFINEMENT_H
#define MSD_VO_CORE_SUBPIXEL_REFINEMENT_H

#include <opencv2/core.hpp>

#include <string>

namespace msd_vo
{

/**
 * @brief Sub-pixel refinement of matched positions.
 *
 * FAST corners sit on integer pixels, and the four corners of a circular match are detected
 * independently, so they observe slightly different scene points (up to half a pixel each way).
 * The refinement takes the patch around the anchor corner (current left image, integer position)
 * and finds, in each of the other three images, the sub-pixel position where that patch fits
 * best: zero-mean SSD on the 3x3 integer offsets around the matched corner (moving to a lower
 * neighbour up to max_shift_px times), then a parabola through the cost along x and along y.
 */
struct RefinementParams
{
  bool enabled = true;     ///< refine matched positions to sub-pixel accuracy
  int patch_radius_px = 3; ///< compared patch is (2r+1) x (2r+1) [px]
  int max_shift_px = 2;    ///< how far the integer minimum may move from the matched corner [px]

  /// @return empty when consistent, otherwise what to change.
  std::string validate() const;
};

/**
 * @brief Finds where the anchor patch fits best in @p target near an integer position.
 * @param anchor image of the anchor corner (CV_8UC1)
 * @param anchor_point integer anchor position [px]
 * @param target image to search (CV_8UC1, may be the same size or another)
 * @param start integer matched position in @p target [px]
 * @param refined output: sub-pixel position in @p target [px]
 * @return false (and refined = start) when the patch leaves either image or the cost has no
 *         minimum (flat patch); the match can still be used at pixel accuracy
 */
bool refineMatch(const cv::Mat& anchor, const cv::Point& anchor_point, const cv::Mat& target, const cv::Point& start,
                 const RefinementParams& params, cv::Point2f& refined);

}  // namespace msd_vo

#endif  // MSD_VO_CORE_SUBPIXEL_REFINEMENT_H
