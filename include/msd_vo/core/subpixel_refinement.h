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
 * Zero-mean SSD is blind to a brightness offset but not to a gain: when the target image is brighter
 * by a factor (an exposure step), the cost of a correct shift grows with the patch's contrast and
 * the minimum moves towards the higher-contrast side. A target image brighter or darker than the
 * anchor's by gain_change_threshold or more is therefore compared by normalised cross-correlation
 * (PatchCost::Ncc), which ignores gain and offset. It is not used for every target because its
 * normalisation by the target patch's own contrast adds noise to the fit: on the synthetic drives
 * without exposure steps it was better on some and worse on others.
 *
 * Hand-written: OpenCV's cv::matchTemplate computes such a cost surface (TM_SQDIFF or TM_CCOEFF_NORMED)
 * but costs a call with its set-up per match for 9 values; cv::calcOpticalFlowPyrLK refines
 * iteratively but has no brightness offset term, and in our runs on kitti_raw_0001 it gave a
 * larger rotational error.
 */
/// @brief How SubpixelRefiner compares the anchor patch with a target patch.
enum class PatchCost
{
  ZeroMeanSsd,  ///< SSD after removing each patch's mean: ignores a brightness offset
  Ncc           ///< 1 - zero-mean normalised cross-correlation: ignores offset and gain
};

struct RefinementParams
{
  bool enabled = true;     ///< refine matched positions to sub-pixel accuracy
  /// Compared patch is (2r+1) x (2r+1) [px]. 2 (5x5) measured better than 3 with the sliding
  /// window on five of seven rendered drives and on kitti_odom06_0050's rotation; 3 is better on
  /// kitti_raw_0001 (README, The refiner's descent); on a smooth texture 2 is less precise
  /// (test_subpixel_refinement).
  int patch_radius_px = 2;
  int max_shift_px = 2;    ///< how far the integer minimum may move from the matched corner [px]
  /// A target image brighter or darker than the anchor image by at least this fraction (median
  /// ratio of the matched patches' mean grey levels, see patchBrightness()) is refined with
  /// PatchCost::Ncc instead of PatchCost::ZeroMeanSsd; 0 compares every target so.
  double gain_change_threshold = 0.1;

  /// @return empty when consistent, otherwise what to change.
  std::string validate() const;
  /// @brief The cost for a target image @p brightness_ratio times as bright as the anchor image.
  PatchCost costFor(double brightness_ratio) const;
};

/**
 * @brief Refines matches of one anchor corner in other images (see RefinementParams).
 */
class SubpixelRefiner
{
public:
  explicit SubpixelRefiner(const RefinementParams& params);

  /**
   * @brief Takes the patch around @p point of @p image (CV_8UC1, kept by reference: do not change
   *        its pixels while refining) as the anchor.
   * @return false when the patch leaves the image; refine() then fails too
   */
  bool setAnchor(const cv::Mat& image, const cv::Point& point);

  /**
   * @brief Where the anchor patch fits best in @p target near the integer position @p start.
   * @param refined output: sub-pixel position in @p target [px]; @p start when false is returned
   * @param patch_cost how the patches are compared: PatchCost::Ncc when @p target's exposure differs
   *        from the anchor's by gain_change_threshold or more (the caller knows the images)
   * @return false when the patch leaves the target, the cost keeps sliding past max_shift_px or
   *         is flat (no minimum); the match can still be used at pixel accuracy
   */
  bool refine(const cv::Mat& target, const cv::Point& start, cv::Point2f& refined,
              PatchCost patch_cost = PatchCost::ZeroMeanSsd) const;

private:
  /// The anchor patch against the patch of @p target centred at @p p.
  double cost(const cv::Mat& target, const cv::Point& p, PatchCost patch_cost) const;
  /// The parabola fit's vertex for the anchor patch against its own image (see setAnchor()).
  cv::Point2f selfFitBias(PatchCost patch_cost) const;

  RefinementParams params_;
  std::vector<uchar> patch_;  // the anchor patch, row by row
  int patch_sum_ = 0;         // of its grey values
  long long patch_square_sum_ = 0;
  cv::Mat anchor_image_;      // shares the caller's pixels, for the Ncc bias when first needed
  cv::Point anchor_point_;
  cv::Point2f bias_;          // of PatchCost::ZeroMeanSsd
  mutable cv::Point2f ncc_bias_;
  mutable bool ncc_bias_known_ = false;
  bool valid_ = false;
};

/**
 * @brief Mean grey level of the (2 @p radius + 1)^2 patch centred at @p centre, for comparing the
 *        exposure of two images at matched points. The mean rather than the contrast: a patch's
 *        contrast grows as the camera approaches its texture (finer detail resolved), which on the
 *        synthetic drives made an exposure chained from keyframe to keyframe drift by 1-2 % each;
 *        the mean does not change with the scale.
 * @return -1 when the patch leaves @p image (CV_8UC1)
 */
double patchBrightness(const cv::Mat& image, const cv::Point& centre, int radius);

/**
 * @brief @p patch (CV_8UC1, odd width and height) as it looks when its scene is seen @p scale times
 *        larger, magnified (scale > 1) or shrunk about its centre pixel: a track's patch from where it
 *        was born, compared with a later image that sees the point closer or farther. Bilinear
 *        (cv::warpAffine); where a shrunk patch needs pixels beyond its border, the border pixels
 *        are repeated.
 * @return @p patch itself at scale 1; @p patch unchanged for a scale that is not positive and finite
 */
cv::Mat scaledPatch(const cv::Mat& patch, double scale);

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
                 const RefinementParams& params, cv::Point2f& refined, PatchCost patch_cost = PatchCost::ZeroMeanSsd);

}  // namespace msd_vo

#endif  // MSD_VO_CORE_SUBPIXEL_REFINEMENT_H
