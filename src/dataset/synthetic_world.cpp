#include "msd_vo/dataset/synthetic_world.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

namespace msd_vo
{
namespace synthetic_detail
{

struct Octave
{
  double frequency = 1.0;   // [1/m]
  double wavelength = 1.0;  // [m]
  double amplitude = 0.0;   // [grey levels]
  double cos_angle = 1.0;   // frequency * cos and sin of the lattice's rotation:
  double sin_angle = 0.0;   // no octave lines up with the surface axes
  double offset_a = 0.0;    // [lattice cells]
  double offset_b = 0.0;
  std::uint32_t seed = 0;
};

struct CompiledLayer
{
  ShapeLayer layer;
  double inv_cell_a = 1.0;     // [1/m]
  double inv_cell_b = 1.0;
  double offset_a = 0.0;       // [cells]
  double offset_b = 0.0;
  double smallest_cell = 1.0;  // [m]
  double mean = 0.0;           // expected offset where the layer is faded out [grey levels]
  std::uint32_t seed = 0;
};

struct CompiledTexture
{
  double grey = 128.0;
  bool shaded = true;
  std::vector<Octave> octaves;  // coarse to fine
  std::vector<CompiledLayer> layers;
};

enum class PrimitiveKind
{
  Box,
  Cylinder
};

struct Primitive
{
  PrimitiveKind kind = PrimitiveKind::Box;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  // bounds [m]
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // cylinder axis [m]
  double radius = 0.0;                               // [m]
  int texture = 0;
  int surface = 0;  // pieces of one long box share it: no edge between them
  Eigen::Vector3d texture_origin = Eigen::Vector3d::Zero();  // the texture is glued to it [m]
};

struct Road
{
  double along_min = 0.0;  // extent along its axis [m]
  double along_max = 0.0;
  double lateral = 0.0;    // the other coordinate of the centre line [m]
  int axis = 0;            // 0: along x, 1: along y
  std::uint32_t seed = 0;
};

struct Scene
{
  std::vector<Primitive> primitives;
  std::vector<CompiledTexture> textures;
  bool has_ground = false;
  int ground_texture = -1;
  int verge_texture = -1;  // ground off the roads of a town
  std::vector<Road> roads;
  double road_half_width = 0.0;
  double sky_horizon = 215.0;
  double sky_zenith = 175.0;
  double sky_clouds = 8.0;
  std::uint32_t sky_seed = 0x2545f491U;
  RenderParams render;
};

}  // namespace synthetic_detail

namespace
{

using synthetic_detail::CompiledLayer;
using synthetic_detail::CompiledTexture;
using synthetic_detail::Octave;
using synthetic_detail::Primitive;
using synthetic_detail::PrimitiveKind;
using synthetic_detail::Road;
using synthetic_detail::Scene;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr double kNear = 0.05;  // nearest depth a ray can hit [m]
constexpr int kTile = 16;       // culling tile edge [px]
constexpr double kAmbient = 0.55;
constexpr double kDiffuse = 0.45;
constexpr double kMarkingGrey = 205.0;

// Surface ids of the centre samples: a pixel whose id differs from a
// neighbour's lies on a silhouette, face or ground-region edge and is supersampled.
constexpr std::int32_t kIdSky = 0;
constexpr std::int32_t kIdRoad = 1;
constexpr std::int32_t kIdVerge = 2;
constexpr std::int32_t kIdFirstPrimitive = 8;

// Lattice hashing for the procedural textures: neither OpenCV nor Eigen has
// procedural noise, and seeding a std:: engine per lattice point would be far
// too slow for hundreds of millions of samples. A lowbias32-style finaliser.
inline std::uint32_t mixBits(std::uint32_t h)
{
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

inline std::uint32_t hashCell(std::int32_t x, std::int32_t y, std::uint32_t seed)
{
  return mixBits((static_cast<std::uint32_t>(x) * 0x8da6b343U) ^ (static_cast<std::uint32_t>(y) * 0xd8163841U) ^ seed);
}

/// floor() as an integer; the texture coordinates stay far inside the int range.
inline std::int32_t floorToInt(double x)
{
  const auto i = static_cast<std::int32_t>(x);
  return i - (x < i ? 1 : 0);
}

inline double unitFloat(std::uint32_t h)
{
  return static_cast<double>(h >> 8) * (1.0 / 16777216.0);
}

inline double lerp(double a, double b, double t)
{
  return a + (b - a) * t;
}

/// One-multiply finaliser: enough for noise lattice values, which only need to look random.
inline double latticeValue(std::uint32_t h)
{
  h ^= h >> 16;
  h *= 0x45d9f3bU;
  h ^= h >> 16;
  return unitFloat(h);
}

/// Smoothly interpolated random lattice values in [-1, 1].
inline double valueNoise(double x, double y, std::uint32_t seed)
{
  const std::int32_t ix = floorToInt(x);
  const std::int32_t iy = floorToInt(y);
  const double tx = x - ix;
  const double ty = y - iy;
  const double sx = tx * tx * (3.0 - 2.0 * tx);
  const double sy = ty * ty * (3.0 - 2.0 * ty);
  const std::uint32_t x0 = static_cast<std::uint32_t>(ix) * 0x8da6b343U;
  const std::uint32_t x1 = x0 + 0x8da6b343U;
  const std::uint32_t y0 = (static_cast<std::uint32_t>(iy) * 0xd8163841U) ^ seed;
  const std::uint32_t y1 = (y0 ^ seed) + 0xd8163841U;
  const double v00 = latticeValue(x0 ^ y0);
  const double v10 = latticeValue(x1 ^ y0);
  const double v01 = latticeValue(x0 ^ (y1 ^ seed));
  const double v11 = latticeValue(x1 ^ (y1 ^ seed));
  const double top = v00 + (v10 - v00) * sx;
  const double bottom = v01 + (v11 - v01) * sx;
  return 2.0 * (top + (bottom - top) * sy) - 1.0;
}

/// Box-filtered step: the covered fraction of a pixel footprint whose centre is x footprints inside an edge.
inline double ramp(double x)
{
  return std::clamp(x + 0.5, 0.0, 1.0);
}

/// Weight of a detail of the given wavelength: 1 when it spans >= 4 footprints, 0 at <= 2 (it would alias).
/// Takes 1 / (2 footprint), so that the hot loops multiply instead of divide.
inline double fadeWeight(double wavelength, double inverse_double_footprint)
{
  return std::clamp(wavelength * inverse_double_footprint - 1.0, 0.0, 1.0);
}

/// Footprint of a sample on the surface, with the inverses the texture needs.
struct Footprint
{
  double inverse_a;       // 1 / footprint along the surface's first axis [1/m]
  double inverse_b;       // 1 / footprint along the second axis [1/m]
  double inverse_max;     // 1 / the larger of the two [1/m]
  double inverse_double;  // 1 / (2 * the larger) [1/m]

  Footprint(double fa, double fb)
    : inverse_a(1.0 / fa), inverse_b(1.0 / fb), inverse_max(1.0 / std::max(fa, fb)), inverse_double(0.5 * inverse_max)
  {
  }
};

double shapeOffset(const CompiledLayer& compiled, double a, double b, const Footprint& footprint)
{
  const ShapeLayer& layer = compiled.layer;
  const double ca = a * compiled.inv_cell_a + compiled.offset_a;
  const double cb = b * compiled.inv_cell_b + compiled.offset_b;
  const std::int32_t ia = floorToInt(ca);
  const std::int32_t ib = floorToInt(cb);
  const std::uint32_t h = hashCell(ia, ib, compiled.seed);
  if (unitFloat(h) >= layer.probability)
  {
    return 0.0;
  }
  const std::uint32_t h1 = mixBits(h ^ 0x68e31da4U);
  const std::uint32_t h2 = mixBits(h1 + 0xb5297a4dU);
  const std::uint32_t h3 = mixBits(h2 + 0x1b56c4e9U);
  const std::uint32_t h4 = mixBits(h3 + 0x9e3779b9U);
  const std::uint32_t h5 = mixBits(h4 + 0x7f4a7c15U);
  const double extent_a = lerp(layer.min_fraction, layer.max_fraction, unitFloat(h1));  // [cells]
  const double extent_b = lerp(layer.min_fraction, layer.max_fraction, unitFloat(h2));
  const double start_a = unitFloat(h3) * (1.0 - extent_a);
  const double start_b = unitFloat(h4) * (1.0 - extent_b);
  const double delta = lerp(layer.min_delta, layer.max_delta, unitFloat(h5));
  const double la = ca - ia;  // position in the cell [cells]
  const double lb = cb - ib;
  if (!layer.discs)
  {
    const double inside_a = std::min(la - start_a, start_a + extent_a - la) * layer.cell_a;  // [m]
    const double inside_b = std::min(lb - start_b, start_b + extent_b - lb) * layer.cell_b;
    return delta * ramp(inside_a * footprint.inverse_a) * ramp(inside_b * footprint.inverse_b);
  }
  const double radius = 0.5 * std::min(extent_a * layer.cell_a, extent_b * layer.cell_b);
  const double da = (la - start_a - 0.5 * extent_a) * layer.cell_a;
  const double db = (lb - start_b - 0.5 * extent_b) * layer.cell_b;
  return delta * ramp((radius - std::sqrt(da * da + db * db)) * footprint.inverse_max);
}

/// Unshaded grey of a texture at surface point (a, b) [m] seen with footprints fa, fb [m].
double textureValue(const CompiledTexture& texture, double a, double b, double fa, double fb)
{
  const Footprint footprint(fa, fb);
  double value = texture.grey;
  // Value noise cannot be filtered anisotropically; the larger footprint keeps it alias-free.
  for (const Octave& octave : texture.octaves)
  {
    const double weight = fadeWeight(octave.wavelength, footprint.inverse_double);
    if (weight <= 0.0)
    {
      break;
    }
    const double x = a * octave.cos_angle - b * octave.sin_angle + octave.offset_a;
    const double y = a * octave.sin_angle + b * octave.cos_angle + octave.offset_b;
    value += weight * octave.amplitude * valueNoise(x, y, octave.seed);
  }
  for (const CompiledLayer& layer : texture.layers)
  {
    const double weight = fadeWeight(layer.smallest_cell, footprint.inverse_double);
    value += (1.0 - weight) * layer.mean;
    if (weight > 0.0)
    {
      value += weight * shapeOffset(layer, a, b, footprint);
    }
  }
  return value;
}

CompiledTexture compileTexture(const SurfaceTexture& texture)
{
  if (!(texture.noise_wavelength > 0.0) || texture.noise_octaves < 0 || texture.noise_octaves > 16 ||
      !(texture.noise_gain >= 0.0 && texture.noise_gain <= 1.0) || !std::isfinite(texture.grey) ||
      !std::isfinite(texture.noise_amplitude))
  {
    throw std::invalid_argument("SurfaceTexture: noise_wavelength must be > 0, noise_octaves in 0..16, "
                                "noise_gain in 0..1, grey and noise_amplitude finite");
  }
  CompiledTexture compiled;
  compiled.grey = texture.grey;
  compiled.shaded = texture.shaded;
  std::uint32_t state = mixBits(texture.seed ^ 0x5bd1e995U);
  const auto next = [&state]() {
    state = mixBits(state + 0x9e3779b9U);
    return state;
  };
  double wavelength = texture.noise_wavelength;
  double amplitude = texture.noise_amplitude;
  for (int i = 0; i < texture.noise_octaves; ++i)
  {
    if (i > 0 && std::abs(amplitude) < 1.0)
    {
      break;  // finer octaves would add less than a grey level: not worth their cost
    }
    Octave octave;
    octave.wavelength = wavelength;
    octave.frequency = 1.0 / wavelength;
    octave.amplitude = amplitude;
    const double angle = 2.0 * kPi * unitFloat(next());
    octave.cos_angle = std::cos(angle) * octave.frequency;
    octave.sin_angle = std::sin(angle) * octave.frequency;
    octave.offset_a = 1000.0 * unitFloat(next());
    octave.offset_b = 1000.0 * unitFloat(next());
    octave.seed = next();
    compiled.octaves.push_back(octave);
    wavelength *= 0.5;
    amplitude *= texture.noise_gain;
  }
  for (const ShapeLayer& layer : texture.shapes)
  {
    if (!(layer.cell_a > 0.0) || !(layer.cell_b > 0.0) || !(layer.probability >= 0.0 && layer.probability <= 1.0) ||
        !(layer.min_fraction >= 0.0 && layer.min_fraction <= layer.max_fraction && layer.max_fraction <= 1.0))
    {
      throw std::invalid_argument("ShapeLayer: cells must be > 0, probability in 0..1, "
                                  "0 <= min_fraction <= max_fraction <= 1");
    }
    CompiledLayer compiled_layer;
    compiled_layer.layer = layer;
    compiled_layer.inv_cell_a = 1.0 / layer.cell_a;
    compiled_layer.inv_cell_b = 1.0 / layer.cell_b;
    compiled_layer.offset_a = 1000.0 * unitFloat(next());
    compiled_layer.offset_b = 1000.0 * unitFloat(next());
    compiled_layer.smallest_cell = std::min(layer.cell_a, layer.cell_b);
    compiled_layer.seed = next();
    const double fraction = 0.5 * (layer.min_fraction + layer.max_fraction);
    const double coverage = layer.discs ? 0.25 * kPi * fraction * fraction * compiled_layer.smallest_cell *
                                              compiled_layer.smallest_cell / (layer.cell_a * layer.cell_b)
                                        : fraction * fraction;
    compiled_layer.mean = layer.probability * coverage * 0.5 * (layer.min_delta + layer.max_delta);
    compiled.layers.push_back(compiled_layer);
  }
  return compiled;
}

// --- ray casting --------------------------------------------------------------

/// Slab test. face = 2 * axis + (1 if the entered face's normal points along +axis).
inline bool intersectBox(const Primitive& box, const Eigen::Vector3d& origin, const Eigen::Vector3d& inverse,
                         double& t_hit, int& face)
{
  double t_near = -kInfinity;
  double t_far = kInfinity;
  int axis_near = 0;
  for (int k = 0; k < 3; ++k)
  {
    double t0 = (box.lo[k] - origin[k]) * inverse[k];
    double t1 = (box.hi[k] - origin[k]) * inverse[k];
    if (t0 > t1)
    {
      std::swap(t0, t1);
    }
    if (t0 > t_near)
    {
      t_near = t0;
      axis_near = k;
    }
    t_far = std::min(t_far, t1);
  }
  if (t_near > t_far || t_near <= 1e-9)
  {
    return false;  // a miss, or the origin is inside or past the box
  }
  t_hit = t_near;
  face = 2 * axis_near + (inverse[axis_near] < 0.0 ? 1 : 0);
  return true;
}

/// Vertical cylinder with caps. face 0: mantle, 1: top cap, 2: bottom cap.
inline bool intersectCylinder(const Primitive& cylinder, const Eigen::Vector3d& origin,
                              const Eigen::Vector3d& direction, double& t_hit, int& face)
{
  const double ex = origin.x() - cylinder.centre.x();
  const double ey = origin.y() - cylinder.centre.y();
  const double r2 = cylinder.radius * cylinder.radius;
  double best = kInfinity;
  const double a = direction.x() * direction.x() + direction.y() * direction.y();
  if (a > 1e-18)
  {
    const double half_b = ex * direction.x() + ey * direction.y();
    const double c = ex * ex + ey * ey - r2;
    const double discriminant = half_b * half_b - a * c;
    if (discriminant >= 0.0)
    {
      const double t = (-half_b - std::sqrt(discriminant)) / a;
      const double z = origin.z() + t * direction.z();
      if (t > 1e-9 && z >= cylinder.lo.z() && z <= cylinder.hi.z())
      {
        best = t;
        face = 0;
      }
    }
  }
  const auto cap = [&](double z, int cap_face) {
    const double t = (z - origin.z()) / direction.z();
    if (t > 1e-9 && t < best)
    {
      const double px = ex + t * direction.x();
      const double py = ey + t * direction.y();
      if (px * px + py * py <= r2)
      {
        best = t;
        face = cap_face;
      }
    }
  };
  if (direction.z() < 0.0 && origin.z() > cylinder.hi.z())
  {
    cap(cylinder.hi.z(), 1);
  }
  else if (direction.z() > 0.0 && origin.z() < cylinder.lo.z())
  {
    cap(cylinder.lo.z(), 2);
  }
  if (best == kInfinity)
  {
    return false;
  }
  t_hit = best;
  return true;
}

inline bool intersectPrimitive(const Primitive& primitive, const Eigen::Vector3d& origin,
                               const Eigen::Vector3d& direction, const Eigen::Vector3d& inverse, double& t_hit,
                               int& face)
{
  return primitive.kind == PrimitiveKind::Box ? intersectBox(primitive, origin, inverse, t_hit, face)
                                              : intersectCylinder(primitive, origin, direction, t_hit, face);
}

Eigen::Vector3d safeInverse(const Eigen::Vector3d& direction)
{
  Eigen::Vector3d inverse;
  for (int k = 0; k < 3; ++k)
  {
    // Keeps (bound - origin) * inverse away from 0 * inf = NaN.
    const double d = std::abs(direction[k]) < 1e-12 ? std::copysign(1e-12, direction[k]) : direction[k];
    inverse[k] = 1.0 / d;
  }
  return inverse;
}

/// Surface frame at a hit: outward normal, texture axes and coordinates.
struct Surface
{
  Eigen::Vector3d normal;
  Eigen::Vector3d axis_a;
  Eigen::Vector3d axis_b;
  double a = 0.0;
  double b = 0.0;
};

Surface surfaceAt(const Primitive& primitive, int face, const Eigen::Vector3d& world_point)
{
  // Texture coordinates from the primitive's texture origin: zero (exactly the world point) for
  // the town, the car for a moving car, so its texture moves with it.
  const Eigen::Vector3d point = world_point - primitive.texture_origin;
  Surface surface;
  if (primitive.kind == PrimitiveKind::Cylinder && face == 0)
  {
    const double rx = world_point.x() - primitive.centre.x();
    const double ry = world_point.y() - primitive.centre.y();
    const double angle = std::atan2(ry, rx);
    const double c = std::cos(angle);
    const double s = std::sin(angle);
    surface.normal = Eigen::Vector3d(c, s, 0.0);
    surface.axis_a = Eigen::Vector3d(-s, c, 0.0);
    surface.axis_b = Eigen::Vector3d::UnitZ();
    surface.a = angle * primitive.radius;
    surface.b = point.z();
    return surface;
  }
  int axis = 2;
  double sign = 1.0;
  if (primitive.kind == PrimitiveKind::Cylinder)
  {
    sign = face == 1 ? 1.0 : -1.0;
  }
  else
  {
    axis = face / 2;
    sign = (face % 2 == 1) ? 1.0 : -1.0;
  }
  surface.normal = Eigen::Vector3d::Zero();
  surface.normal[axis] = sign;
  const int first = axis == 0 ? 1 : 0;
  const int second = axis == 2 ? 1 : 2;
  surface.axis_a = Eigen::Vector3d::Unit(first);
  surface.axis_b = Eigen::Vector3d::Unit(second);
  surface.a = point[first];
  surface.b = point[second];
  return surface;
}

double skyValue(const Scene& scene, const Eigen::Vector3d& direction)
{
  const Eigen::Vector3d n = direction.normalized();
  const double elevation = n.z();
  if (elevation <= 0.0)
  {
    return scene.sky_horizon;
  }
  double value = scene.sky_horizon + (scene.sky_zenith - scene.sky_horizon) * std::sqrt(elevation);
  if (scene.sky_clouds > 0.0)
  {
    // Clouds depend on the direction only: infinitely far, no disparity.
    const double k = 1.5 / (elevation + 0.15);
    const double x = n.x() * k;
    const double y = n.y() * k;
    const double clouds = 0.6 * valueNoise(x, y, scene.sky_seed) +
                          0.3 * valueNoise(2.03 * x, 2.03 * y, scene.sky_seed + 1U) +
                          0.1 * valueNoise(4.1 * x, 4.1 * y, scene.sky_seed + 2U);
    value += scene.sky_clouds * clouds * std::min(1.0, 4.0 * elevation);
  }
  return value;
}

/// Road markings: a dashed centre line and dashed parking-lane lines, dashes jittered per cell.
double markingCoverage(const Road& road, double half_width, double along, double lateral, double f_along,
                       double f_lateral)
{
  struct Line
  {
    double offset;      // lateral position [m]
    double half_width;  // [m]
    double cell;        // dash cell length [m]
    double min_dash;    // [m]
    double max_dash;
    std::uint32_t salt;
  };
  const Line lines[] = { { 0.0, 0.07, 9.0, 2.5, 4.0, 1U },
                         { half_width - 2.0, 0.05, 6.0, 0.8, 2.2, 2U },
                         { -(half_width - 2.0), 0.05, 6.0, 0.8, 2.2, 3U } };
  double coverage = 0.0;
  for (const Line& line : lines)
  {
    const double across = ramp((line.half_width - std::abs(lateral - line.offset)) / f_lateral);
    if (across <= 0.0)
    {
      continue;
    }
    const double cell = std::floor(along / line.cell);
    const std::uint32_t h = hashCell(static_cast<std::int32_t>(cell), static_cast<std::int32_t>(line.salt), road.seed);
    const double dash = lerp(line.min_dash, line.max_dash, unitFloat(mixBits(h + 17U)));
    // Dashes stay 0.5 m inside their cell, so the ramps are never cut by a cell border.
    const double start = cell * line.cell + 0.5 + unitFloat(h) * (line.cell - 1.0 - dash);
    double lengthwise = ramp(std::min(along - start, start + dash - along) / f_along);
    const double weight = fadeWeight(line.cell, 0.5 / f_along);
    lengthwise = weight * lengthwise + (1.0 - weight) * 0.5 * (line.min_dash + line.max_dash) / line.cell;
    coverage = std::max(coverage, 0.85 * across * lengthwise);
  }
  return coverage;
}

/// The ground's region at a point: kIdRoad on a road (or without roads), kIdVerge elsewhere.
std::int32_t groundRegion(const Scene& scene, const Eigen::Vector3d& point)
{
  if (scene.roads.empty())
  {
    return kIdRoad;
  }
  for (const Road& road : scene.roads)
  {
    const double along = point[road.axis];
    if (along >= road.along_min && along <= road.along_max &&
        std::abs(point[1 - road.axis] - road.lateral) <= scene.road_half_width)
    {
      return kIdRoad;
    }
  }
  return kIdVerge;
}

double groundValue(const Scene& scene, const Eigen::Vector3d& point, double f_x, double f_y)
{
  if (scene.roads.empty())
  {
    return textureValue(scene.textures[scene.ground_texture], point.x(), point.y(), f_x, f_y);
  }
  int inside = 0;
  const Road* road_hit = nullptr;
  for (const Road& road : scene.roads)
  {
    const double along = point[road.axis];
    const double lateral = point[1 - road.axis] - road.lateral;
    if (along >= road.along_min && along <= road.along_max && std::abs(lateral) <= scene.road_half_width)
    {
      ++inside;
      road_hit = &road;
    }
  }
  if (inside == 0)
  {
    return textureValue(scene.textures[scene.verge_texture], point.x(), point.y(), f_x, f_y);
  }
  double value = textureValue(scene.textures[scene.ground_texture], point.x(), point.y(), f_x, f_y);
  if (inside == 1)  // no markings inside intersections
  {
    const double along = point[road_hit->axis];
    const double lateral = point[1 - road_hit->axis] - road_hit->lateral;
    const double f_along = road_hit->axis == 0 ? f_x : f_y;
    const double f_lateral = road_hit->axis == 0 ? f_y : f_x;
    const double coverage = markingCoverage(*road_hit, scene.road_half_width, along, lateral, f_along, f_lateral);
    value += (kMarkingGrey - value) * coverage;
  }
  return value;
}

/// Runs body(row) for every row, rows handed out in small chunks to the workers.
void parallelRows(int rows, int threads, const std::function<void(int)>& body)
{
  int workers = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  workers = std::max(1, std::min(workers, rows));
  if (workers == 1)
  {
    for (int row = 0; row < rows; ++row)
    {
      body(row);
    }
    return;
  }
  constexpr int kChunk = 4;
  std::atomic<int> next{ 0 };
  const auto work = [&]() {
    while (true)
    {
      const int begin = next.fetch_add(kChunk);
      if (begin >= rows)
      {
        break;
      }
      const int end = std::min(rows, begin + kChunk);
      for (int row = begin; row < end; ++row)
      {
        body(row);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < workers; ++i)
  {
    pool.emplace_back(work);
  }
  work();
  for (std::thread& thread : pool)
  {
    thread.join();
  }
}

/// Renders one view: per-tile candidate lists, one prefiltered ray per pixel, n x n rays on edges.
class ViewRenderer
{
public:
  ViewRenderer(const Scene& scene, const StereoCamera& camera, const Eigen::Isometry3d& T_world_camera, cv::Size size)
    : scene_(scene)
    , fx_(camera.fx)
    , fy_(camera.fy)
    , cx_(camera.cx)
    , cy_(camera.cy)
    , rotation_(T_world_camera.rotation())
    , centre_(T_world_camera.translation())
    , size_(size)
  {
    axis_x_ = rotation_.col(0);
    axis_y_ = rotation_.col(1);
    axis_z_ = rotation_.col(2);
    const double elevation = scene.render.sun_elevation * kPi / 180.0;
    const double azimuth = scene.render.sun_azimuth * kPi / 180.0;
    sun_ = Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                           std::sin(elevation));
    fog_rate_ = scene.render.fog_distance > 0.0 ? 1.0 / scene.render.fog_distance : 0.0;
  }

  cv::Mat run()
  {
    buildTiles();
    const int width = size_.width;
    const int height = size_.height;
    cv::Mat image(size_, CV_32FC1);
    std::vector<std::int32_t> ids(static_cast<std::size_t>(width) * height);
    const int threads = scene_.render.threads;
    parallelRows(height, threads, [&](int v) {
      float* out = image.ptr<float>(v);
      std::int32_t* id_row = ids.data() + static_cast<std::size_t>(v) * width;
      for (int u = 0; u < width; ++u)
      {
        const Ray ray = trace(u, v, tileOf(u, v));
        id_row[u] = surfaceId(ray);
        out[u] = static_cast<float>(shade(ray, 1.0));
      }
    });
    const int n = std::clamp(scene_.render.edge_samples, 1, 8);
    if (n == 1)
    {
      return image;
    }
    parallelRows(height, threads, [&](int v) {
      float* out = image.ptr<float>(v);
      for (int u = 0; u < width; ++u)
      {
        if (!onEdge(ids, u, v))
        {
          continue;
        }
        out[u] = static_cast<float>(multisample(u, v, n, tileOf(u, v)));
      }
    });
    return image;
  }

private:
  struct Candidate
  {
    double z_min;  // lower bound of the primitive's depth in this view [m]
    int index;
  };

  const std::vector<Candidate>& tileOf(int u, int v) const
  {
    return tiles_[static_cast<std::size_t>(v / kTile) * tiles_x_ + u / kTile];
  }

  bool onEdge(const std::vector<std::int32_t>& ids, int u, int v) const
  {
    const int width = size_.width;
    // An edge crossing this pixel's square separates its centre from the
    // centre of a 4-neighbour, or (a corner clipping the square) of a diagonal one.
    const std::int32_t id = ids[static_cast<std::size_t>(v) * width + u];
    for (int dv = -1; dv <= 1; ++dv)
    {
      const int y = v + dv;
      if (y < 0 || y >= size_.height)
      {
        continue;
      }
      for (int du = -1; du <= 1; ++du)
      {
        const int x = u + du;
        if (x >= 0 && x < width && ids[static_cast<std::size_t>(y) * width + x] != id)
        {
          return true;
        }
      }
    }
    return false;
  }

  /// Culls each primitive to the tiles its (near-clipped) projected bounding box touches.
  void buildTiles()
  {
    tiles_x_ = (size_.width + kTile - 1) / kTile;
    const int tiles_y = (size_.height + kTile - 1) / kTile;
    tiles_.assign(static_cast<std::size_t>(tiles_x_) * tiles_y, {});
    const Eigen::Matrix3d world_to_camera = rotation_.transpose();
    for (std::size_t index = 0; index < scene_.primitives.size(); ++index)
    {
      const Primitive& primitive = scene_.primitives[index];
      Eigen::Vector3d corners[8];
      for (int c = 0; c < 8; ++c)
      {
        const Eigen::Vector3d corner((c & 1) ? primitive.hi.x() : primitive.lo.x(),
                                     (c & 2) ? primitive.hi.y() : primitive.lo.y(),
                                     (c & 4) ? primitive.hi.z() : primitive.lo.z());
        corners[c] = world_to_camera * (corner - centre_);
      }
      double u_min = kInfinity, u_max = -kInfinity, v_min = kInfinity, v_max = -kInfinity, z_min = kInfinity;
      const auto include = [&](const Eigen::Vector3d& q) {
        const double u = fx_ * q.x() / q.z() + cx_;
        const double v = fy_ * q.y() / q.z() + cy_;
        u_min = std::min(u_min, u);
        u_max = std::max(u_max, u);
        v_min = std::min(v_min, v);
        v_max = std::max(v_max, v);
        z_min = std::min(z_min, q.z());
      };
      for (int c = 0; c < 8; ++c)
      {
        if (corners[c].z() >= kNear)
        {
          include(corners[c]);
        }
        for (int bit = 1; bit < 8; bit <<= 1)
        {
          if (c & bit)
          {
            continue;
          }
          const Eigen::Vector3d& a = corners[c];
          const Eigen::Vector3d& b = corners[c | bit];
          if ((a.z() - kNear) * (b.z() - kNear) < 0.0)
          {
            include(a + (kNear - a.z()) / (b.z() - a.z()) * (b - a));
          }
        }
      }
      if (z_min == kInfinity)
      {
        continue;  // entirely behind the camera
      }
      // 2 px margin: edge samples reach 0.5 px beyond their pixel.
      const double col_lo = std::max(0.0, std::floor(u_min - 2.0));
      const double col_hi = std::min(size_.width - 1.0, std::ceil(u_max + 2.0));
      const double row_lo = std::max(0.0, std::floor(v_min - 2.0));
      const double row_hi = std::min(size_.height - 1.0, std::ceil(v_max + 2.0));
      if (col_lo > col_hi || row_lo > row_hi)
      {
        continue;
      }
      const int tx0 = static_cast<int>(col_lo) / kTile;
      const int tx1 = static_cast<int>(col_hi) / kTile;
      const int ty0 = static_cast<int>(row_lo) / kTile;
      const int ty1 = static_cast<int>(row_hi) / kTile;
      for (int ty = ty0; ty <= ty1; ++ty)
      {
        for (int tx = tx0; tx <= tx1; ++tx)
        {
          tiles_[static_cast<std::size_t>(ty) * tiles_x_ + tx].push_back({ z_min, static_cast<int>(index) });
        }
      }
    }
    for (std::vector<Candidate>& tile : tiles_)
    {
      std::sort(tile.begin(), tile.end(), [](const Candidate& a, const Candidate& b) {
        return a.z_min < b.z_min || (a.z_min == b.z_min && a.index < b.index);
      });
    }
  }

  /// A traced ray: direction with camera-z = 1, so that t is the depth [m].
  struct Ray
  {
    Eigen::Vector3d direction;
    double t = kInfinity;
    int index = -1;  // primitive, or -1 for the ground (t finite) or the sky (t infinite)
    int face = 0;
  };

  Ray trace(double u, double v, const std::vector<Candidate>& candidates) const
  {
    Ray ray;
    ray.direction = axis_z_ + ((u - cx_) / fx_) * axis_x_ + ((v - cy_) / fy_) * axis_y_;
    if (scene_.has_ground && ray.direction.z() < 0.0 && centre_.z() > 0.0)
    {
      ray.t = -centre_.z() / ray.direction.z();
    }
    const Eigen::Vector3d inverse = safeInverse(ray.direction);
    for (const Candidate& candidate : candidates)
    {
      if (candidate.z_min >= ray.t)
      {
        break;  // sorted by depth: nothing further can be nearer
      }
      double t = 0.0;
      int face = 0;
      if (intersectPrimitive(scene_.primitives[candidate.index], centre_, ray.direction, inverse, t, face) && t < ray.t)
      {
        ray.t = t;
        ray.index = candidate.index;
        ray.face = face;
      }
    }
    return ray;
  }

  std::int32_t surfaceId(const Ray& ray) const
  {
    if (ray.t == kInfinity)
    {
      return kIdSky;
    }
    if (ray.index < 0)
    {
      return groundRegion(scene_, centre_ + ray.t * ray.direction);
    }
    return kIdFirstPrimitive + 8 * scene_.primitives[ray.index].surface + ray.face;
  }

  /// Grey seen along a traced ray; spacing is the sample spacing [px] that sets the prefilter footprint.
  double shade(const Ray& ray, double spacing) const
  {
    if (ray.t == kInfinity)
    {
      return skyValue(scene_, ray.direction);
    }
    const Eigen::Vector3d& direction = ray.direction;
    const Eigen::Vector3d point = centre_ + ray.t * direction;
    Surface surface;
    if (ray.index < 0)
    {
      surface.normal = Eigen::Vector3d::UnitZ();
      surface.axis_a = Eigen::Vector3d::UnitX();
      surface.axis_b = Eigen::Vector3d::UnitY();
      surface.a = point.x();
      surface.b = point.y();
    }
    else
    {
      surface = surfaceAt(scene_.primitives[ray.index], ray.face, point);
    }
    // Ray differentials: how far the hit point moves on the surface per pixel step in u and in v.
    double n_dot_d = surface.normal.dot(direction);
    if (std::abs(n_dot_d) < 1e-6)
    {
      n_dot_d = std::copysign(1e-6, n_dot_d);
    }
    const Eigen::Vector3d dp_du =
        (spacing * ray.t / fx_) * (axis_x_ - (surface.normal.dot(axis_x_) / n_dot_d) * direction);
    const Eigen::Vector3d dp_dv =
        (spacing * ray.t / fy_) * (axis_y_ - (surface.normal.dot(axis_y_) / n_dot_d) * direction);
    const double fa = std::abs(dp_du.dot(surface.axis_a)) + std::abs(dp_dv.dot(surface.axis_a)) + 1e-9;
    const double fb = std::abs(dp_du.dot(surface.axis_b)) + std::abs(dp_dv.dot(surface.axis_b)) + 1e-9;
    double value = 0.0;
    bool shaded = true;
    if (ray.index < 0)
    {
      value = groundValue(scene_, point, fa, fb);
    }
    else
    {
      const CompiledTexture& texture = scene_.textures[scene_.primitives[ray.index].texture];
      value = textureValue(texture, surface.a, surface.b, fa, fb);
      shaded = texture.shaded;
    }
    if (shaded)
    {
      value *= kAmbient + kDiffuse * std::max(0.0, surface.normal.dot(sun_));
    }
    if (fog_rate_ > 0.0)
    {
      // 1 / (1 + x + x^2 / 2) instead of exp(-x): the same haze, a tenth of the cost.
      const double x = ray.t * direction.norm() * fog_rate_;
      const double visibility = 1.0 / (1.0 + x * (1.0 + 0.5 * x));
      value = scene_.sky_horizon + (value - scene_.sky_horizon) * visibility;
    }
    return value;
  }

  /**
   * Grey of a pixel on an edge, multisampled: n^2 rays on a rank-1 lattice
   * (x = k / N, y = k (n + 1) / N mod 1, so every ray has its own column and
   * row and a near-vertical or near-horizontal edge is located to 1 / n^2 px)
   * find the coverage of each surface; each surface is then shaded once, at
   * the centre of its rays, prefiltered at the pixel footprint like its
   * neighbours.
   */
  double multisample(int u, int v, int n, const std::vector<Candidate>& candidates) const
  {
    struct Part
    {
      std::int32_t id;
      int count;
      double du;
      double dv;
      double first_du;
      double first_dv;
    };
    Part parts[64];
    int part_count = 0;
    const int count = n * n;
    for (int k = 0; k < count; ++k)
    {
      const double du = (k + 0.5) / count - 0.5;
      const double dv = ((k * (n + 1)) % count + 0.5) / count - 0.5;
      const std::int32_t id = surfaceId(trace(u + du, v + dv, candidates));
      int p = 0;
      while (p < part_count && parts[p].id != id)
      {
        ++p;
      }
      if (p == part_count)
      {
        parts[part_count++] = Part{ id, 0, 0.0, 0.0, du, dv };
      }
      ++parts[p].count;
      parts[p].du += du;
      parts[p].dv += dv;
    }
    double sum = 0.0;
    for (int p = 0; p < part_count; ++p)
    {
      const Part& part = parts[p];
      Ray ray = trace(u + part.du / part.count, v + part.dv / part.count, candidates);
      if (surfaceId(ray) != part.id)
      {
        ray = trace(u + part.first_du, v + part.first_dv, candidates);  // the centre fell on another surface
      }
      sum += part.count * shade(ray, 1.0);
    }
    return sum / count;
  }

  const Scene& scene_;
  double fx_;
  double fy_;
  double cx_;
  double cy_;
  Eigen::Matrix3d rotation_;  // world from camera
  Eigen::Vector3d centre_;    // camera centre, world frame
  Eigen::Vector3d axis_x_;
  Eigen::Vector3d axis_y_;
  Eigen::Vector3d axis_z_;
  Eigen::Vector3d sun_;
  double fog_rate_ = 0.0;
  cv::Size size_;
  int tiles_x_ = 0;
  std::vector<std::vector<Candidate>> tiles_;
};

// --- town generation --------------------------------------------------------------

struct Rect2
{
  Eigen::Vector2d lo;
  Eigen::Vector2d hi;

  bool overlaps(const Rect2& other, double margin) const
  {
    return lo.x() < other.hi.x() + margin && other.lo.x() < hi.x() + margin && lo.y() < other.hi.y() + margin &&
           other.lo.y() < hi.y() + margin;
  }
};

/// A street in its own coordinates: 'along' its axis, 'lateral' from the centre line.
struct StreetFrame
{
  int axis = 0;
  double along_min = 0.0;
  double along_max = 0.0;
  double lateral = 0.0;  // world coordinate of the centre line across the axis [m]

  Rect2 rect(double along0, double along1, double lateral0, double lateral1) const
  {
    const double l0 = lateral + std::min(lateral0, lateral1);
    const double l1 = lateral + std::max(lateral0, lateral1);
    const double a0 = std::min(along0, along1);
    const double a1 = std::max(along0, along1);
    return axis == 0 ? Rect2{ { a0, l0 }, { a1, l1 } } : Rect2{ { l0, a0 }, { l1, a1 } };
  }

  Eigen::Vector2d point(double along, double lateral_offset) const
  {
    return axis == 0 ? Eigen::Vector2d(along, lateral + lateral_offset) :
                       Eigen::Vector2d(lateral + lateral_offset, along);
  }
};

ShapeLayer shapeLayer(double cell_a, double cell_b, double probability, double min_fraction, double max_fraction,
                      double min_delta, double max_delta, bool discs)
{
  ShapeLayer layer;
  layer.cell_a = cell_a;
  layer.cell_b = cell_b;
  layer.probability = probability;
  layer.min_fraction = min_fraction;
  layer.max_fraction = max_fraction;
  layer.min_delta = min_delta;
  layer.max_delta = max_delta;
  layer.discs = discs;
  return layer;
}

SurfaceTexture noiseTexture(SeededRandom& random, double grey_lo, double grey_hi, double amplitude, double wavelength,
                            int octaves)
{
  SurfaceTexture texture;
  texture.grey = random.uniform(grey_lo, grey_hi);
  texture.noise_amplitude = amplitude;
  texture.noise_wavelength = wavelength;
  texture.noise_octaves = octaves;
  texture.noise_gain = 0.8;
  texture.seed = random.bits();
  return texture;
}

// The contrasts below are chosen so that FAST (threshold 20) finds corners
// on every kind of surface, at several scales; the finest layers only show
// up close (they fade out beyond a few metres, see fadeWeight).

SurfaceTexture facadeTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 85.0, 185.0, random.uniform(18.0, 30.0), random.uniform(1.0, 2.0), 4);
  const bool dark_windows = random.chance(0.75);
  const double window_a = random.uniform(2.2, 4.0);
  const double window_b = random.uniform(2.8, 3.6);
  const double window_probability = random.uniform(0.6, 0.95);
  const double panel_a = random.uniform(0.7, 1.2);
  const double panel_b = random.uniform(0.5, 0.9);
  const double spot = random.uniform(0.22, 0.35);
  const double speck = random.uniform(0.08, 0.12);
  texture.shapes = {
    shapeLayer(window_a, window_b, window_probability, 0.35, 0.75, dark_windows ? -90.0 : 30.0,
               dark_windows ? -35.0 : 80.0, false),
    shapeLayer(panel_a, panel_b, 0.4, 0.2, 0.85, -60.0, 60.0, false),
    shapeLayer(spot, spot, 0.45, 0.3, 0.9, -70.0, 70.0, true),
    shapeLayer(speck, speck * 1.3, 0.45, 0.3, 0.9, -60.0, 60.0, false),
    shapeLayer(0.05, 0.05, 0.4, 0.4, 0.9, -45.0, 45.0, true),
  };
  return texture;
}

SurfaceTexture roadTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 78.0, 95.0, 16.0, 1.2, 4);
  texture.shapes = {
    shapeLayer(2.5, 4.0, 0.2, 0.3, 0.9, -25.0, 25.0, false),    // repairs
    shapeLayer(0.35, 0.2, 0.25, 0.3, 0.9, -40.0, 40.0, false),  // cracks and stains
    shapeLayer(0.12, 0.12, 0.5, 0.3, 0.8, -55.0, 55.0, true),   // gravel
    shapeLayer(0.05, 0.05, 0.5, 0.4, 0.9, -40.0, 40.0, true),   // grit
  };
  return texture;
}

SurfaceTexture vergeTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 95.0, 120.0, 30.0, 1.2, 4);
  texture.shapes = {
    shapeLayer(1.5, 1.5, 0.3, 0.3, 0.9, -40.0, 40.0, false),
    shapeLayer(0.5, 0.5, 0.55, 0.3, 0.9, -50.0, 50.0, true),
    shapeLayer(0.12, 0.12, 0.5, 0.3, 0.9, -45.0, 45.0, true),
  };
  return texture;
}

SurfaceTexture sidewalkTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 130.0, 170.0, 14.0, 1.0, 4);
  // Irregular slabs: random extents, so the joints never form a regular grid.
  const double slab_a = random.uniform(0.55, 0.75);
  const double slab_b = random.uniform(0.4, 0.55);
  texture.shapes = {
    shapeLayer(slab_a, slab_b, 0.8, 0.55, 0.95, -35.0, 35.0, false),
    shapeLayer(1.7, 1.7, 0.3, 0.3, 0.9, -30.0, 15.0, true),
    shapeLayer(0.1, 0.1, 0.4, 0.3, 0.9, -45.0, 45.0, true),
  };
  return texture;
}

SurfaceTexture carBodyTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 40.0, 215.0, 15.0, 0.8, 4);
  const double panel = random.uniform(0.9, 1.4);
  texture.shapes = {
    shapeLayer(panel, 0.55, 0.6, 0.25, 0.8, -60.0, 60.0, false),  // doors, lights, plates
    shapeLayer(0.3, 0.25, 0.4, 0.3, 0.8, -60.0, 60.0, false),
  };
  return texture;
}

SurfaceTexture truckBoxTexture(SeededRandom& random)
{
  // A printed cargo box: lettering and pictures at several scales, as contrasted as a facade.
  SurfaceTexture texture = noiseTexture(random, 90.0, 170.0, 20.0, 1.5, 4);
  texture.shapes = {
    shapeLayer(random.uniform(1.5, 2.5), random.uniform(1.0, 1.6), 0.6, 0.4, 0.85, -80.0, 80.0, false),  // pictures
    shapeLayer(0.45, 0.6, 0.55, 0.4, 0.8, -90.0, 90.0, false),                                           // letters
    shapeLayer(0.25, 0.25, 0.45, 0.3, 0.9, -70.0, 70.0, true),
    shapeLayer(0.1, 0.13, 0.45, 0.3, 0.9, -60.0, 60.0, false),
    shapeLayer(0.05, 0.05, 0.4, 0.4, 0.9, -45.0, 45.0, true),
  };
  return texture;
}

SurfaceTexture glassTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 30.0, 70.0, 25.0, 0.8, 4);
  texture.shapes = { shapeLayer(0.5, 0.4, 0.5, 0.3, 0.9, -20.0, 60.0, false) };  // reflections
  return texture;
}

SurfaceTexture crownTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 70.0, 110.0, 25.0, 0.8, 4);
  texture.shapes = {
    shapeLayer(0.35, 0.35, 0.75, 0.4, 1.0, -60.0, 60.0, true),  // leaves
    shapeLayer(0.12, 0.12, 0.6, 0.4, 1.0, -45.0, 45.0, true),   // twigs
  };
  return texture;
}

SurfaceTexture trunkTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 55.0, 85.0, 22.0, 0.4, 4);
  texture.shapes = { shapeLayer(0.15, 0.4, 0.5, 0.3, 0.9, -40.0, 40.0, false) };  // bark
  return texture;
}

SurfaceTexture poleTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 90.0, 150.0, 12.0, 0.6, 4);
  texture.shapes = { shapeLayer(0.3, 0.5, 0.3, 0.3, 0.9, -40.0, 40.0, false) };  // stickers, rust
  return texture;
}

SurfaceTexture signTexture(SeededRandom& random, double size)
{
  SurfaceTexture texture = noiseTexture(random, 60.0, 220.0, 8.0, 0.3, 3);
  texture.shapes = { shapeLayer(size * 0.5, size * 0.5, 0.7, 0.3, 0.9, -90.0, 90.0, false) };  // symbols
  return texture;
}

SurfaceTexture furnitureTexture(SeededRandom& random)
{
  SurfaceTexture texture = noiseTexture(random, 50.0, 200.0, 18.0, 0.5, 4);
  texture.shapes = { shapeLayer(0.3, 0.3, 0.5, 0.3, 0.9, -60.0, 60.0, false) };  // labels
  return texture;
}

/// The dark underbody of a car or truck.
SurfaceTexture chassisTexture(SeededRandom& random)
{
  return noiseTexture(random, 28.0, 45.0, 8.0, 0.5, 3);
}

}  // namespace

CarShape CarShape::draw(SeededRandom& random)
{
  CarShape car;
  car.length = random.uniform(3.8, 4.8);
  car.width = random.uniform(1.65, 1.9);
  car.kerb_gap = random.uniform(0.2, 0.4);
  car.hood = random.uniform(0.7, 1.1);
  car.trunk = random.uniform(0.5, 0.9);
  car.roof = random.uniform(1.35, 1.55);
  car.body = carBodyTexture(random);
  car.glass = glassTexture(random);
  car.chassis = chassisTexture(random);
  return car;
}

CarShape CarShape::drawTruck(SeededRandom& random)
{
  // The "cabin" of addCar is the cargo box: it starts 0.15 m behind the front and ends at the back.
  // Its print is as contrasted as a facade, so that its features outnumber the street's.
  CarShape truck;
  truck.length = random.uniform(11.0, 13.0);
  truck.width = 2.5;
  truck.kerb_gap = 0.3;
  truck.hood = 0.15;
  truck.trunk = 0.0;
  truck.roof = random.uniform(3.6, 4.0);
  truck.body = carBodyTexture(random);
  truck.glass = truckBoxTexture(random);
  truck.chassis = chassisTexture(random);
  return truck;
}

void SyntheticWorld::addCar(const CarShape& car, const Eigen::Vector2d& footprint_lo,
                            const Eigen::Vector2d& footprint_hi, const Eigen::Vector2d& forward, bool moving)
{
  const int axis = forward.y() == 0.0 ? 0 : 1;
  if (std::abs(forward[axis]) != 1.0 || forward[1 - axis] != 0.0)
  {
    throw std::invalid_argument("SyntheticWorld::addCar: forward must be a world axis, (+-1, 0) or (0, +-1)");
  }
  const Eigen::Vector3d origin =
      moving ? Eigen::Vector3d(0.5 * (footprint_lo.x() + footprint_hi.x()), 0.5 * (footprint_lo.y() + footprint_hi.y()),
                               0.0) :
               Eigen::Vector3d::Zero();
  const auto add = [&](Eigen::Vector2d lo, Eigen::Vector2d hi, double z0, double z1, const SurfaceTexture& texture) {
    addBox(Eigen::Vector3d(lo.x(), lo.y(), z0), Eigen::Vector3d(hi.x(), hi.y(), z1), texture, origin);
  };
  const double inset = 0.06;  // the chassis under the body
  add(footprint_lo.array() + inset, footprint_hi.array() - inset, 0.0, 0.5, car.chassis);
  add(footprint_lo, footprint_hi, 0.5, 1.0, car.body);
  Eigen::Vector2d cabin_lo = footprint_lo;
  Eigen::Vector2d cabin_hi = footprint_hi;
  const double glass_inset = 0.12;  // the cabin is narrower than the body
  cabin_lo[1 - axis] += glass_inset;
  cabin_hi[1 - axis] -= glass_inset;
  cabin_lo[axis] += forward[axis] < 0.0 ? car.hood : car.trunk;
  cabin_hi[axis] -= forward[axis] < 0.0 ? car.trunk : car.hood;
  add(cabin_lo, cabin_hi, 1.0, car.roof, car.glass);
}

SyntheticWorld::SyntheticWorld() : scene_(std::make_unique<synthetic_detail::Scene>())
{
}

SyntheticWorld::~SyntheticWorld() = default;

SyntheticWorld::SyntheticWorld(const SyntheticWorld& other)
  : scene_(std::make_unique<synthetic_detail::Scene>(*other.scene_))
{
}

SyntheticWorld::SyntheticWorld(SyntheticWorld&& other) noexcept = default;

SyntheticWorld& SyntheticWorld::operator=(const SyntheticWorld& other)
{
  if (this != &other)
  {
    scene_ = std::make_unique<synthetic_detail::Scene>(*other.scene_);
  }
  return *this;
}

SyntheticWorld& SyntheticWorld::operator=(SyntheticWorld&& other) noexcept = default;

std::size_t SyntheticWorld::primitiveCount() const
{
  return scene_->primitives.size();
}

const RenderParams& SyntheticWorld::renderParams() const
{
  return scene_->render;
}

void SyntheticWorld::setRenderParams(const RenderParams& params)
{
  scene_->render = params;
}

int SyntheticWorld::addBox(const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner,
                           const SurfaceTexture& texture, const Eigen::Vector3d& texture_origin)
{
  if (!(min_corner.array() < max_corner.array()).all() || !min_corner.allFinite() || !max_corner.allFinite())
  {
    throw std::invalid_argument("SyntheticWorld::addBox: min_corner must be below max_corner in x, y and z");
  }
  if (!texture_origin.allFinite())
  {
    throw std::invalid_argument("SyntheticWorld::addBox: texture_origin must be finite");
  }
  Primitive box;
  box.kind = PrimitiveKind::Box;
  box.lo = min_corner;
  box.hi = max_corner;
  box.texture_origin = texture_origin;
  scene_->textures.push_back(compileTexture(texture));
  box.texture = static_cast<int>(scene_->textures.size()) - 1;
  box.surface = static_cast<int>(scene_->primitives.size());
  scene_->primitives.push_back(box);
  return static_cast<int>(scene_->primitives.size()) - 1;
}

int SyntheticWorld::addCylinder(const Eigen::Vector2d& centre, double radius, double z_min, double z_max,
                                const SurfaceTexture& texture)
{
  if (!(radius > 0.0) || !(z_min < z_max) || !centre.allFinite() || !std::isfinite(radius) || !std::isfinite(z_max) ||
      !std::isfinite(z_min))
  {
    throw std::invalid_argument("SyntheticWorld::addCylinder: radius must be > 0 and z_min < z_max");
  }
  Primitive cylinder;
  cylinder.kind = PrimitiveKind::Cylinder;
  cylinder.centre = centre;
  cylinder.radius = radius;
  cylinder.lo = Eigen::Vector3d(centre.x() - radius, centre.y() - radius, z_min);
  cylinder.hi = Eigen::Vector3d(centre.x() + radius, centre.y() + radius, z_max);
  scene_->textures.push_back(compileTexture(texture));
  cylinder.texture = static_cast<int>(scene_->textures.size()) - 1;
  cylinder.surface = static_cast<int>(scene_->primitives.size());
  scene_->primitives.push_back(cylinder);
  return static_cast<int>(scene_->primitives.size()) - 1;
}

void SyntheticWorld::setGround(const SurfaceTexture& texture)
{
  scene_->textures.push_back(compileTexture(texture));
  scene_->ground_texture = static_cast<int>(scene_->textures.size()) - 1;
  scene_->has_ground = true;
}

void SyntheticWorld::setSky(double horizon_grey, double zenith_grey, double cloud_amplitude)
{
  scene_->sky_horizon = horizon_grey;
  scene_->sky_zenith = zenith_grey;
  scene_->sky_clouds = cloud_amplitude;
}

std::optional<SyntheticWorld::Hit> SyntheticWorld::intersect(const Eigen::Vector3d& origin,
                                                             const Eigen::Vector3d& direction) const
{
  const double length = direction.norm();
  if (!(length > 0.0) || !std::isfinite(length))
  {
    return std::nullopt;
  }
  const Eigen::Vector3d unit = direction / length;
  const Eigen::Vector3d inverse = safeInverse(unit);
  double best_t = kInfinity;
  int best_index = kGround;
  int best_face = 0;
  if (scene_->has_ground && unit.z() < 0.0 && origin.z() > 0.0)
  {
    best_t = -origin.z() / unit.z();
  }
  for (std::size_t i = 0; i < scene_->primitives.size(); ++i)
  {
    double t = 0.0;
    int face = 0;
    if (intersectPrimitive(scene_->primitives[i], origin, unit, inverse, t, face) && t < best_t)
    {
      best_t = t;
      best_index = static_cast<int>(i);
      best_face = face;
    }
  }
  if (best_t == kInfinity)
  {
    return std::nullopt;
  }
  Hit hit;
  hit.distance = best_t;
  hit.point = origin + best_t * unit;
  hit.primitive = best_index;
  hit.normal = best_index == kGround ? Eigen::Vector3d::UnitZ() :
                                       surfaceAt(scene_->primitives[best_index], best_face, hit.point).normal;
  return hit;
}

double SyntheticWorld::clearance(const Eigen::Vector2d& xy) const
{
  double nearest = kInfinity;
  for (const Primitive& primitive : scene_->primitives)
  {
    double distance = 0.0;
    if (primitive.kind == PrimitiveKind::Cylinder)
    {
      distance = std::max(0.0, (xy - primitive.centre).norm() - primitive.radius);
    }
    else
    {
      const double dx = std::max({ primitive.lo.x() - xy.x(), 0.0, xy.x() - primitive.hi.x() });
      const double dy = std::max({ primitive.lo.y() - xy.y(), 0.0, xy.y() - primitive.hi.y() });
      distance = std::sqrt(dx * dx + dy * dy);
    }
    nearest = std::min(nearest, distance);
  }
  return nearest;
}

cv::Mat SyntheticWorld::renderView(const StereoCamera& camera, const Eigen::Isometry3d& T_world_camera,
                                   cv::Size size) const
{
  if (size.width <= 0 || size.height <= 0)
  {
    throw std::invalid_argument("SyntheticWorld::renderView: the image size must be positive");
  }
  if (!(camera.fx > 0.0) || !(camera.fy > 0.0) || !std::isfinite(camera.cx) || !std::isfinite(camera.cy))
  {
    throw std::invalid_argument("SyntheticWorld::renderView: fx and fy must be > 0, cx and cy finite");
  }
  ViewRenderer renderer(*scene_, camera, T_world_camera, size);
  return renderer.run();
}

void SyntheticWorld::render(const StereoCamera& camera, const Eigen::Isometry3d& T_world_left, cv::Size size,
                            cv::Mat& left, cv::Mat& right) const
{
  const Eigen::Isometry3d T_world_right = T_world_left * Eigen::Translation3d(camera.baseline, 0.0, 0.0);
  renderView(camera, T_world_left, size).convertTo(left, CV_8U);
  renderView(camera, T_world_right, size).convertTo(right, CV_8U);
}

SyntheticWorld SyntheticWorld::makeTown(const std::vector<StreetSegment>& streets, std::uint32_t seed,
                                        const TownParams& params)
{
  const double hw = params.road_half_width;
  const double sw = params.sidewalk_width;
  if (!(hw > 2.5) || !(sw > 1.0) || !(params.sidewalk_height > 0.0) || !(params.max_setback >= 0.3))
  {
    throw std::invalid_argument("TownParams: road_half_width must be > 2.5 m, sidewalk_width > 1 m, "
                                "sidewalk_height > 0, max_setback >= 0.3 m");
  }
  std::vector<StreetFrame> frames;
  for (std::size_t i = 0; i < streets.size(); ++i)
  {
    const Eigen::Vector2d delta = streets[i].to - streets[i].from;
    StreetFrame frame;
    if (std::abs(delta.y()) < 1e-9 && std::abs(delta.x()) >= 1.0)
    {
      frame.axis = 0;
    }
    else if (std::abs(delta.x()) < 1e-9 && std::abs(delta.y()) >= 1.0)
    {
      frame.axis = 1;
    }
    else
    {
      throw std::invalid_argument("SyntheticWorld::makeTown: street " + std::to_string(i) +
                                  " is not axis-aligned or is shorter than 1 m");
    }
    frame.along_min = std::min(streets[i].from[frame.axis], streets[i].to[frame.axis]);
    frame.along_max = std::max(streets[i].from[frame.axis], streets[i].to[frame.axis]);
    frame.lateral = streets[i].from[1 - frame.axis];
    frames.push_back(frame);
  }
  std::vector<Rect2> corridors;
  std::vector<Rect2> road_bands;
  for (const StreetFrame& frame : frames)
  {
    corridors.push_back(frame.rect(frame.along_min, frame.along_max, -(hw + sw), hw + sw));
    road_bands.push_back(frame.rect(frame.along_min, frame.along_max, -hw, hw));
  }
  const auto crossesOtherStreet = [&](const Rect2& rect, std::size_t own, double margin) {
    for (std::size_t j = 0; j < corridors.size(); ++j)
    {
      if (j != own && rect.overlaps(corridors[j], margin))
      {
        return true;
      }
    }
    return false;
  };

  SeededRandom random(seed);
  SyntheticWorld world;
  Scene& scene = *world.scene_;
  scene.sky_seed = random.bits();
  world.setGround(roadTexture(random));
  scene.textures.push_back(compileTexture(vergeTexture(random)));
  scene.verge_texture = static_cast<int>(scene.textures.size()) - 1;
  scene.road_half_width = hw;
  for (const StreetFrame& frame : frames)
  {
    Road road;
    road.along_min = frame.along_min;
    road.along_max = frame.along_max;
    road.lateral = frame.lateral;
    road.axis = frame.axis;
    road.seed = random.bits();
    scene.roads.push_back(road);
  }
  const auto addRect = [&world](const Rect2& rect, double z0, double z1, const SurfaceTexture& texture) {
    world.addBox(Eigen::Vector3d(rect.lo.x(), rect.lo.y(), z0), Eigen::Vector3d(rect.hi.x(), rect.hi.y(), z1), texture);
  };

  // Sidewalks, cut where other streets cross. A corner square belongs to the
  // street listed first, so no two kerb boxes overlap (coplanar tops would flicker).
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    const StreetFrame& frame = frames[i];
    for (const double side : { -1.0, 1.0 })
    {
      const Rect2 strip = frame.rect(frame.along_min, frame.along_max, side * hw, side * (hw + sw));
      std::vector<std::pair<double, double>> pieces = { { frame.along_min, frame.along_max } };
      for (std::size_t j = 0; j < frames.size(); ++j)
      {
        if (j == i)
        {
          continue;
        }
        const Rect2& cutter = j < i ? corridors[j] : road_bands[j];
        if (!strip.overlaps(cutter, 0.0))
        {
          continue;
        }
        const double cut_lo = cutter.lo[frame.axis];
        const double cut_hi = cutter.hi[frame.axis];
        std::vector<std::pair<double, double>> kept;
        for (const auto& piece : pieces)
        {
          if (cut_hi <= piece.first || cut_lo >= piece.second)
          {
            kept.push_back(piece);
            continue;
          }
          if (cut_lo > piece.first)
          {
            kept.emplace_back(piece.first, cut_lo);
          }
          if (cut_hi < piece.second)
          {
            kept.emplace_back(cut_hi, piece.second);
          }
        }
        pieces = kept;
      }
      const SurfaceTexture texture = sidewalkTexture(random);
      for (const auto& piece : pieces)
      {
        if (piece.second - piece.first <= 0.3)
        {
          continue;
        }
        // Cut into short boxes of one surface: a long box's screen bounds
        // would put it on the candidate list of far too many pixels.
        const int parts = static_cast<int>(std::ceil((piece.second - piece.first) / 6.0));
        const int surface = static_cast<int>(scene.primitives.size());
        for (int k = 0; k < parts; ++k)
        {
          const double from = lerp(piece.first, piece.second, static_cast<double>(k) / parts);
          const double to =
              k + 1 == parts ? piece.second : lerp(piece.first, piece.second, static_cast<double>(k + 1) / parts);
          addRect(frame.rect(from, to, side * hw, side * (hw + sw)), 0.0, params.sidewalk_height, texture);
          scene.primitives.back().surface = surface;
        }
      }
    }
  }

  // Buildings: first one closing each dead end, then rows along both sides.
  std::vector<Rect2> buildings;
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    const StreetFrame& frame = frames[i];
    for (const double end : { -1.0, 1.0 })
    {
      const double edge = end > 0.0 ? frame.along_max + 0.5 : frame.along_min - 0.5;
      const double depth = random.uniform(8.0, 14.0);
      const double reach = hw + sw + random.uniform(4.0, 10.0);
      const Rect2 rect = frame.rect(edge, edge + end * depth, -reach, reach);
      const double height = random.uniform(8.0, 25.0);
      const SurfaceTexture texture = facadeTexture(random);
      if (!crossesOtherStreet(rect, i, 0.5))
      {
        addRect(rect, 0.0, height, texture);
        buildings.push_back(rect);
      }
    }
  }
  // The second row stands behind the deepest first-row building: it shows
  // through gaps, above low buildings and across intersections.
  const double second_row = hw + sw + params.max_setback + 16.0;
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    const StreetFrame& frame = frames[i];
    for (const double side : { -1.0, 1.0 })
    {
      for (int row = 0; row < 2; ++row)
      {
        double along = frame.along_min + random.uniform(-3.0, 3.0);
        while (along < frame.along_max)
        {
          const double width = random.uniform(7.0, 20.0);
          const double setback = row == 0 ? random.uniform(0.3, params.max_setback) : random.uniform(1.0, 8.0);
          const double depth = row == 0 ? random.uniform(7.0, 16.0) : random.uniform(10.0, 20.0);
          double height = random.chance(0.2) ? random.uniform(20.0, 35.0) : random.uniform(5.0, 20.0);
          height += row == 0 ? 0.0 : 8.0;
          const double gap = random.chance(0.35) ? random.uniform(2.0, 10.0) : random.uniform(0.0, 0.6);
          const SurfaceTexture texture = facadeTexture(random);
          const double front = (row == 0 ? hw + sw : second_row) + setback;
          const Rect2 rect = frame.rect(along, along + width, side * front, side * (front + depth));
          bool free = !crossesOtherStreet(rect, i, 0.5);
          for (const Rect2& other : buildings)
          {
            free = free && !rect.overlaps(other, 0.05);
          }
          if (free)
          {
            addRect(rect, 0.0, height, texture);
            buildings.push_back(rect);
          }
          along += width + gap;
        }
      }
    }
  }

  // Parked cars along the kerbs, never near an intersection.
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    const StreetFrame& frame = frames[i];
    for (const double side : { -1.0, 1.0 })
    {
      double along = frame.along_min + random.uniform(2.0, 10.0);
      while (along < frame.along_max - 6.0)
      {
        const bool park = random.chance(params.parked_car_probability);
        const CarShape car = CarShape::draw(random);
        const double outer = side * (hw - car.kerb_gap);
        const double inner = side * (hw - car.kerb_gap - car.width);
        const Rect2 rect = frame.rect(along, along + car.length, inner, outer);
        if (park && !crossesOtherStreet(rect, i, 6.0))
        {
          Eigen::Vector2d backward = Eigen::Vector2d::Zero();
          backward[frame.axis] = -1.0;  // facing the lower end of the street
          world.addCar(car, rect.lo, rect.hi, backward, false);
          along += car.length + random.uniform(1.0, 7.0);
        }
        else
        {
          along += random.uniform(3.0, 9.0);
        }
      }
    }
  }

  // Poles with signs, trees and street furniture on the sidewalks, clear of intersections.
  std::vector<Rect2> furniture;
  const auto placeable = [&](const Rect2& rect, std::size_t own) {
    if (crossesOtherStreet(rect, own, 1.5))
    {
      return false;
    }
    for (const Rect2& other : furniture)
    {
      if (rect.overlaps(other, 0.3))
      {
        return false;
      }
    }
    return true;
  };
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    const StreetFrame& frame = frames[i];
    for (const double side : { -1.0, 1.0 })
    {
      for (double along = frame.along_min + random.uniform(5.0, 20.0); along < frame.along_max;
           along += random.uniform(15.0, 40.0))
      {
        const double radius = random.uniform(0.07, 0.12);
        const double height = random.uniform(4.0, 8.0);
        const bool sign = random.chance(0.45);
        const double sign_bottom = random.uniform(1.9, 2.4);
        const double sign_size = random.uniform(0.45, 0.8);
        const SurfaceTexture pole = poleTexture(random);
        const SurfaceTexture plate = signTexture(random, sign_size);
        const Eigen::Vector2d centre = frame.point(along, side * (hw + 0.45));
        const Rect2 rect{ centre.array() - radius, centre.array() + radius };
        if (!placeable(rect, i))
        {
          continue;
        }
        world.addCylinder(centre, radius, 0.0, height, pole);
        furniture.push_back(rect);
        if (sign)
        {
          // The plate faces the traffic: thin along the street, on the road side of the pole.
          const Eigen::Vector2d plate_centre = frame.point(along + radius + 0.03, side * (hw + 0.45));
          addRect(frame.rect(plate_centre[frame.axis] - 0.02, plate_centre[frame.axis] + 0.02,
                             side * (hw + 0.45) - sign_size * 0.5, side * (hw + 0.45) + sign_size * 0.5),
                  sign_bottom, sign_bottom + sign_size, plate);
        }
      }
      for (double along = frame.along_min + random.uniform(3.0, 12.0); along < frame.along_max;
           along += random.uniform(8.0, 20.0))
      {
        const bool tree = random.chance(0.5);
        const double trunk_radius = random.uniform(0.15, 0.25);
        const double crown_radius = random.uniform(1.2, 2.2);
        const double crown_bottom = random.uniform(2.6, 3.2);
        const double crown_height = random.uniform(2.5, 4.0);
        const double lateral = hw + sw - random.uniform(0.9, 1.2);
        const SurfaceTexture trunk = trunkTexture(random);
        const SurfaceTexture crown = crownTexture(random);
        const Eigen::Vector2d centre = frame.point(along, side * lateral);
        const Rect2 rect{ centre.array() - trunk_radius, centre.array() + trunk_radius };
        if (!tree || !placeable(rect, i))
        {
          continue;
        }
        world.addCylinder(centre, trunk_radius, 0.0, crown_bottom + 0.5, trunk);
        world.addCylinder(centre, crown_radius, crown_bottom, crown_bottom + crown_height, crown);
        furniture.push_back(rect);
      }
      for (double along = frame.along_min + random.uniform(5.0, 25.0); along < frame.along_max;
           along += random.uniform(10.0, 30.0))
      {
        const bool present = random.chance(0.5);
        const double length = random.uniform(0.4, 1.2);
        const double width = random.uniform(0.4, 1.0);
        const double height = random.uniform(0.6, 1.6);
        const double lateral = hw + random.uniform(0.6, sw - 1.4);
        const SurfaceTexture texture = furnitureTexture(random);
        const Rect2 rect = frame.rect(along, along + length, side * lateral, side * (lateral + width));
        if (!present || !placeable(rect, i))
        {
          continue;
        }
        addRect(rect, params.sidewalk_height, height, texture);
        furniture.push_back(rect);
      }
    }
  }
  return world;
}

}  // namespace msd_vo
