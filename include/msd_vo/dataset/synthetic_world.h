#ifndef MSD_VO_DATASET_SYNTHETIC_WORLD_H
#define MSD_VO_DATASET_SYNTHETIC_WORLD_H

#include "msd_vo/core/stereo_camera.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

namespace msd_vo
{

namespace synthetic_detail
{
struct Scene;  // defined in synthetic_world.cpp
}  // namespace synthetic_detail

/**
 * @brief Uniform random numbers from a seeded std::mt19937, the same on every platform.
 *
 * std::uniform_real_distribution and friends are implementation-defined (they
 * differ between standard libraries); mt19937's raw output is not, so
 * everything drawn through this class is reproducible everywhere.
 */
class SeededRandom
{
public:
  explicit SeededRandom(std::uint32_t seed) : engine_(seed)
  {
  }

  /// @brief A number in [lo, hi).
  double uniform(double lo, double hi)
  {
    return lo + (hi - lo) * (static_cast<double>(engine_()) * (1.0 / 4294967296.0));
  }

  /// @brief True with probability @p p.
  bool chance(double p)
  {
    return uniform(0.0, 1.0) < p;
  }

  /// @brief 32 random bits (e.g. a seed for something else).
  std::uint32_t bits()
  {
    return static_cast<std::uint32_t>(engine_());
  }

private:
  std::mt19937 engine_;
};

/**
 * @brief A layer of random shapes on a surface: rectangles or discs, at most one per cell.
 *
 * The surface is cut into cells of cell_a x cell_b; each cell draws (from a
 * hash of its index and the texture seed) whether it holds a shape, its size,
 * position and grey offset. So the pattern is random, never a repeated tile.
 */
struct ShapeLayer
{
  double cell_a = 1.0;         ///< cell size along the surface's first axis [m], > 0
  double cell_b = 1.0;         ///< cell size along the surface's second axis [m], > 0
  double probability = 0.5;    ///< chance that a cell holds a shape, 0..1
  double min_fraction = 0.3;   ///< smallest shape extent, as a fraction of the cell, 0..1
  double max_fraction = 0.9;   ///< largest shape extent, as a fraction of the cell, min_fraction..1
  double min_delta = -40.0;    ///< lowest grey offset of a shape [grey levels]
  double max_delta = 40.0;     ///< highest grey offset of a shape [grey levels]
  bool discs = false;          ///< discs (diameter = the smaller extent) instead of rectangles
};

/**
 * @brief Procedural texture of a surface, a function of the surface point.
 *
 * Grey = grey + sum of noise octaves + shape layers, then shaded by the sun.
 * Surface coordinates (a, b) are world coordinates [m]: for a box face the two
 * world axes in its plane (vertical faces: horizontal axis, then z), for a
 * cylinder mantle the arc length and z, for the ground x and y. So the
 * texture is glued to the world. Detail finer than the pixel footprint is
 * faded out (prefiltered), which keeps the images free of aliasing.
 */
struct SurfaceTexture
{
  double grey = 128.0;            ///< mean grey level before shading [grey levels]
  double noise_amplitude = 0.0;   ///< amplitude of the coarsest value-noise octave [grey levels]
  double noise_wavelength = 2.0;  ///< wavelength of the coarsest octave [m], > 0
  int noise_octaves = 0;          ///< octaves, each half the wavelength (those under 1 grey level are skipped), 0..16
  double noise_gain = 0.6;        ///< amplitude ratio of an octave to the previous one, 0..1
  std::vector<ShapeLayer> shapes;  ///< shape layers added on top of the noise
  bool shaded = true;             ///< false: ignore the sun (the grey is the rendered value)
  std::uint32_t seed = 0;         ///< seed of the noise and shapes; makes equal parameters look different
};

/**
 * @brief Centre line of a straight street of a synthetic town, on the ground (world frame, z up).
 *
 * The street is axis-aligned: from and to differ in x or in y only.
 */
struct StreetSegment
{
  Eigen::Vector2d from = Eigen::Vector2d::Zero();  ///< start of the centre line [m]
  Eigen::Vector2d to = Eigen::Vector2d::Zero();    ///< end of the centre line [m]
};

/// @brief Dimensions of the streets of SyntheticWorld::makeTown.
struct TownParams
{
  double road_half_width = 6.0;   ///< centre line to kerb [m]; parked cars occupy its outer 2 m
  double sidewalk_width = 3.0;    ///< kerb to the building line [m]
  double sidewalk_height = 0.15;  ///< kerb height [m]
  double max_setback = 4.0;       ///< buildings stand 0.3..max_setback behind the building line [m]
  double parked_car_probability = 0.55;  ///< chance of a parked car at each free place [0..1]
};

/// @brief A car's shape and paint: the parked cars of SyntheticWorld::makeTown and the traffic.
struct CarShape
{
  double length = 4.3;    ///< [m]
  double width = 1.8;     ///< [m]
  double kerb_gap = 0.3;  ///< gap to the kerb when parked [m]
  double hood = 0.9;      ///< front of the body to the windscreen [m]
  double trunk = 0.7;     ///< back of the body to the rear window [m]
  double roof = 1.45;     ///< height of the roof [m]; the body spans 0.5..1 m, the cabin 1 m..roof
  SurfaceTexture body;
  SurfaceTexture glass;
  SurfaceTexture chassis;

  /// @brief A car as makeTown draws its parked ones: 3.8-4.8 m long, 1.65-1.9 m wide, random paint.
  static CarShape draw(SeededRandom& random);

  /// @brief A box truck: 11-13 m long, 2.5 m wide, its cargo box (printed with pictures and
  ///        lettering, as contrasted as a facade) up to 3.6-4 m.
  static CarShape drawTruck(SeededRandom& random);
};

/// @brief Parameters of the ray-casting renderer.
struct RenderParams
{
  int threads = 0;              ///< worker threads, 0: one per core; the images do not depend on it
  int edge_samples = 3;         ///< a pixel on a silhouette or face edge takes the surface coverage of n x n rays, 1..8
  double fog_distance = 800.0;  ///< distance at which contrast falls to about 1/e [m]; 0: no fog
  double sun_elevation = 55.0;  ///< sun elevation above the horizon [deg]
  double sun_azimuth = -35.0;   ///< sun azimuth, from +x towards +y [deg]
};

/**
 * @brief An analytic 3-D scene (ground plane z = 0, axis-aligned boxes, vertical
 *        cylinders, sky) rendered by per-pixel ray casting.
 *
 * World frame: x, y horizontal, z up [m]. Cameras use the optical frame
 * (x right, y down, z forward) and the OpenCV pixel convention: pixel (u, v)
 * sees the ray through ((u - cx) / fx, (v - cy) / fy, 1), pixel centres at
 * integer coordinates, each pixel integrating the unit square around its
 * centre. The right camera of a stereo pair is the left one moved by
 * +baseline along its x axis. Rendering is deterministic: same world, same
 * pose, same image, byte for byte, whatever the thread count.
 */
class SyntheticWorld
{
public:
  /// @brief What a ray hit.
  struct Hit
  {
    double distance = 0.0;                              ///< from the ray origin, along the unit direction [m]
    Eigen::Vector3d point = Eigen::Vector3d::Zero();    ///< hit point, world frame [m]
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< outward unit surface normal, world frame
    int primitive = kGround;                            ///< index from addBox/addCylinder, or kGround
  };

  static constexpr int kGround = -1;  ///< Hit::primitive of the ground plane

  /// @brief An empty world: sky only (no ground) until setGround() or add*() is called.
  SyntheticWorld();

  /**
   * @brief Builds a street scene around the given streets: road with markings, kerbs and
   *        sidewalks, facades at varied setbacks with gaps, parked cars, poles, trees and
   *        street furniture, all with random textures from @p seed.
   *
   * Nothing stands on the roads but parked cars (in their outer 2 m); parked cars
   * keep 6 m and poles, trees and furniture 1.5 m from crossing streets. The
   * far end of each street is closed by a building unless another street goes on.
   * @param streets axis-aligned centre lines [m]
   * @param seed seed of every random choice
   * @param params street dimensions
   * @throws std::invalid_argument when a street is not axis-aligned or shorter than 1 m
   */
  static SyntheticWorld makeTown(const std::vector<StreetSegment>& streets, std::uint32_t seed,
                                 const TownParams& params = TownParams());

  /**
   * @brief Adds an axis-aligned box.
   * @param min_corner, max_corner opposite corners, world frame [m]; min < max in each axis
   * @param texture_origin the texture's surface coordinates are those of (point - texture_origin):
   *        zero glues the texture to the world; a moving box (a car of the traffic) passes its own
   *        position, so its texture moves with it [m]
   * @return its primitive index
   */
  int addBox(const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner, const SurfaceTexture& texture,
             const Eigen::Vector3d& texture_origin = Eigen::Vector3d::Zero());

  /**
   * @brief Adds a vertical cylinder with flat caps.
   * @param centre axis position (x, y), world frame [m]
   * @param radius [m], > 0
   * @param z_min, z_max bottom and top [m], z_min < z_max
   * @return its primitive index
   */
  int addCylinder(const Eigen::Vector2d& centre, double radius, double z_min, double z_max,
                  const SurfaceTexture& texture);

  /**
   * @brief Adds a car: its chassis, body and cabin as three boxes.
   * @param footprint_lo, footprint_hi corners of the body on the ground, world frame [m]
   * @param forward the direction the car faces: a world axis, (+-1, 0) or (0, +-1) (the cabin is
   *        hood from the front, trunk from the back)
   * @param moving true: the textures are glued to the car (the footprint's centre is their origin),
   *        so they move with it from one frame's world to the next; false: glued to the world
   * @throws std::invalid_argument when forward is not a world axis or the footprint is empty
   */
  void addCar(const CarShape& car, const Eigen::Vector2d& footprint_lo, const Eigen::Vector2d& footprint_hi,
              const Eigen::Vector2d& forward, bool moving);

  /// @brief Makes the plane z = 0 visible (and solid to rays) with this texture.
  void setGround(const SurfaceTexture& texture);

  /**
   * @brief Sets the sky: a vertical gradient plus faint clouds.
   * @param horizon_grey, zenith_grey grey at the horizon and straight up [grey levels]
   * @param cloud_amplitude contrast of the clouds [grey levels], 0: none
   */
  void setSky(double horizon_grey, double zenith_grey, double cloud_amplitude);

  /// @brief Sets the renderer parameters (threads, edge samples, fog, sun).
  void setRenderParams(const RenderParams& params);

  /// @brief The renderer parameters.
  const RenderParams& renderParams() const;

  /// @brief Number of boxes and cylinders.
  std::size_t primitiveCount() const;

  /**
   * @brief Casts a ray.
   * @param origin ray origin, world frame [m]
   * @param direction ray direction, world frame (any length > 0)
   * @return the nearest hit in front of the origin, or nothing when the ray reaches the sky
   */
  std::optional<Hit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const;

  /**
   * @brief Horizontal distance from a point to the nearest box or cylinder footprint.
   * @param xy point on the ground, world frame [m]
   * @return distance [m] (0 inside a footprint); infinity when there are no primitives
   */
  double clearance(const Eigen::Vector2d& xy) const;

  /**
   * @brief Renders one view without photometric effects.
   * @param camera intrinsics (fx, fy, cx, cy) [px]; the baseline is not used
   * @param T_world_camera pose of the camera (optical frame) in the world frame
   * @param size image size [px]
   * @return CV_32FC1 image of grey levels (about 0..255, not clamped)
   */
  cv::Mat renderView(const StereoCamera& camera, const Eigen::Isometry3d& T_world_camera, cv::Size size) const;

  /**
   * @brief Renders a rectified stereo pair as 8-bit grey images (rounded, clamped to 0..255).
   * @param camera intrinsics and baseline
   * @param T_world_left pose of the left camera (optical frame) in the world frame
   * @param size image size [px]
   * @param left, right receive CV_8UC1 images
   */
  void render(const StereoCamera& camera, const Eigen::Isometry3d& T_world_left, cv::Size size, cv::Mat& left,
              cv::Mat& right) const;

  ~SyntheticWorld();
  SyntheticWorld(const SyntheticWorld& other);
  SyntheticWorld(SyntheticWorld&& other) noexcept;
  SyntheticWorld& operator=(const SyntheticWorld& other);
  SyntheticWorld& operator=(SyntheticWorld&& other) noexcept;

private:
  std::unique_ptr<synthetic_detail::Scene> scene_;
};

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_SYNTHETIC_WORLD_H
