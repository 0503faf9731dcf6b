#ifndef MSD_VO_CORE_SUBPIXEL_REFINEMENT_H
#define MSD_VO_CORE_SUBPIXEL_REFINEMENT_H

#include <opencv2/core.hpp>

#include <string>
#include <vector>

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
 * neighbour up to max_shift_px times), then a parabola through the cost along x and along y,
 * minus the vertex the same fit gives for the anchor patch against itself (the fit's bias on
 * this patch: an exact match then refines to exactly itself).
 *
 * Hand-written: OpenCV's cv::matchTemplate computes such a cost surface but costs a call with
 * its set-up per match for 9 values; cv::calcOpticalFlowPyrLK refines iteratively but has no
 * brightness offset term, and in our runs on kitti_raw_0001 it gave a larger rotational error.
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
 * @brief Refines matches of one anchor corner in other images (see RefinementParams).
 */
class SubpixelRefiner
{
public:
  explicit SubpixelRefiner(const RefinementParams& params);

  /**
   * @brief Takes the patch around @p point of @p image (CV_8UC1, kept by reference) as the anchor.
   * @return false when the patch leaves the image; refine() then fails too
   */
  bool setAnchor(const cv::Mat& image, const cv::Point& point);

  /**
   * @brief Where the anchor patch fits best in @p target near the integer position @p start.
   * @param refined output: sub-pixel position in @p target [px]; @p start when false is returned
   * @return false when the patch leaves the target, the cost keeps sliding past max_shift_px or
   *         is flat (no minimum); the match can still be used at pixel accuracy
   */
  bool refine(const cv::Mat& target, const cv::Point& start, cv::Point2f& refined) const;

private:
  /// Zero-mean SSD between the anchor patch and the patch of @p target centred at @p p.
  double cost(const cv::Mat& target, const cv::Point& p) const;

  RefinementParams params_;
  std::vector<uchar> patch_;  // the anchor patch, row by row
  int patch_sum_ = 0;         // of its grey values
  cv::Point2f bias_;
  bool valid_ = false;
};

/**
 * @brief Finds where the anchor patch fits best in @p target near an integer position (one-off
 *        use of SubpixelRefiner).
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
