#ifndef MSD_VO_CORE_FEATURE_DETECTOR_H
#define MSD_VO_CORE_FEATURE_DETECTOR_H

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Parameters of the corner detector (FAST 9/16 spread over a grid).
 *
 * Defaults chosen on KITTI (1242x375, kitti_raw_0001, border 13 px): threshold
 * 30, at most 7 corners per 40 px cell, no re-detection of weak cells; that gives
 * 910-1109 left corners a frame (median 1024, the stats CSV of kitti_odometry).
 * Re-detection at 10 (min_corners_per_cell > 0) also fills the low-texture cells
 * (sky, road) at about 3 ms a frame more.
 */
struct DetectorParams
{
  int fast_threshold = 30;          ///< FAST intensity threshold [grey levels], 1..254
  int fast_threshold_low = 10;      ///< threshold used again in cells that got too few corners [grey levels], 1..fast_threshold
  int cell_size_px = 40;            ///< nominal grid cell edge [px], >= 1; see DetectionGrid for the exact cells
  int max_corners_per_cell = 7;     ///< cap: keep the strongest N corners per cell [corners], >= 1
  int min_corners_per_cell = 0;     ///< below this a cell is re-detected with fast_threshold_low [corners], 0..max;
                                    ///< 0 = off (the default: on KITTI the extra corners cost ~3 ms a frame)
  bool nonmax_suppression = true;   ///< FAST non-maximum suppression (3x3, on the FAST score) [on/off]
  /// 0 (the default): the thresholds are absolute. > 0: they are meant for an image of this mean
  /// grey and scale with each image's mean grey (over the detection region), so that a change of
  /// exposure or gain finds the same corners [grey levels], 0..255
  double threshold_reference_grey = 0.0;

  /**
   * @brief Checks the ranges and the relations between the fields.
   * @return empty when valid, otherwise a sentence naming the bad value and what to change.
   */
  std::string validate() const;
};

/**
 * @brief The grid of detection cells over the part of an image where corners may lie.
 *
 * The allowed region is x in [border, cols - border), y in [border, rows - border)
 * (a pixel at column x is x px from the left edge and cols - 1 - x px from the right one).
 * It is split into round(width / cell_size) columns and round(height / cell_size)
 * rows (at least 1 each) of equal size up to 1 px: column i covers
 * x - border in [ceil(i * width / columns), ceil((i + 1) * width / columns)).
 * So no cell is a thin sliver at the image edge.
 */
struct DetectionGrid
{
  cv::Rect region;    ///< allowed region in image coordinates [px]; empty when the image is too small
  int columns = 0;    ///< number of cell columns
  int rows = 0;       ///< number of cell rows

  /**
   * @brief Builds the grid for an image.
   * @param image_size image width and height [px]
   * @param border_px minimal distance of a corner from every image edge [px], >= 0
   * @param cell_size_px nominal cell edge [px], >= 1
   */
  DetectionGrid(cv::Size image_size, int border_px, int cell_size_px);

  /// @brief Number of cells (columns * rows); 0 when the region is empty.
  int cellCount() const
  {
    return columns * rows;
  }

  /**
   * @brief Index (row-major) of the cell holding a pixel.
   * @param x, y pixel position in image coordinates [px], inside region
   */
  int cellIndex(int x, int y) const
  {
    const int i = (x - region.x) * columns / region.width;
    const int j = (y - region.y) * rows / region.height;
    return j * columns + i;
  }

  /// @brief Pixel rectangle [px] of cell index (row-major, 0..cellCount()-1).
  cv::Rect cellRect(int index) const;
};

/**
 * @brief FAST corner detector with per-cell bucketing.
 *
 * Runs OpenCV FAST (TYPE_9_16) over the allowed region, sorts the corners into
 * the cells of a DetectionGrid, re-detects every cell that got fewer than
 * min_corners_per_cell corners with fast_threshold_low (FAST on the cell padded
 * by 3 px, so the circle test sees real pixels; horizontally adjacent such cells
 * share one FAST call; the re-detected corners replace the cell's corners), and
 * keeps the max_corners_per_cell strongest of each cell. With threshold_reference_grey both
 * thresholds are first scaled by (the region's mean grey / threshold_reference_grey), rounded and
 * kept in 1..254 (the low one at most the high one).
 *
 * Note that OpenCV's non-maximum suppression is strict: a plateau of equal
 * scores (e.g. the corner of a flat-shaded square in a synthetic image) yields
 * no corner at all. Real images, or rendered ones with noise or shading, do.
 *
 * One object serves a whole sequence and reuses its buffers; it is not
 * thread-safe (use one per thread).
 */
class FeatureDetector
{
public:
  /// @param params must be valid (params.validate() empty; asserted)
  explicit FeatureDetector(const DetectorParams& params);

  const DetectorParams& params() const
  {
    return params_;
  }

  /**
   * @brief Detects corners at least border_px from every image edge.
   *
   * Output: integer positions (pt), FAST score in response, size 7, angle -1,
   * octave 0. Order is deterministic: cells row-major, inside a cell strongest
   * first, equal scores by y then x.
   * An empty image, one that is not CV_8UC1, or one too small for the border
   * gives no corners.
   *
   * @param image 8-bit grey image (CV_8UC1), may be a ROI
   * @param border_px minimal distance of a corner from every edge [px], >= 0;
   *        pass MsdDescriptor::borderPx() so that every corner can be described
   * @param corners cleared, then filled (its capacity is reused)
   */
  void detect(const cv::Mat& image, int border_px, std::vector<cv::KeyPoint>& corners);

private:
  /// Sorts cell strongest first and appends at most max_corners_per_cell of it to corners.
  void keepStrongest(std::vector<cv::KeyPoint>& cell, std::vector<cv::KeyPoint>& corners) const;

  DetectorParams params_;
  // Buffers reused across calls.
  std::vector<cv::KeyPoint> raw_;         ///< high-threshold FAST corners of the whole region
  std::vector<cv::KeyPoint> candidates_;  ///< corners competing for the cells
  std::vector<cv::KeyPoint> fast_out_;    ///< cv::FAST output in ROI coordinates
  std::vector<unsigned char> low_cell_;   ///< per cell: re-detected with the low threshold
  std::vector<int> cell_start_;           ///< counting sort: first index of each cell in order_
  std::vector<int> cursor_;               ///< counting sort: next free slot of each cell
  std::vector<int> order_;                ///< candidates_ indices grouped by cell
  std::vector<cv::KeyPoint> cell_;        ///< corners of the cell being processed
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_FEATURE_DETECTOR_H
