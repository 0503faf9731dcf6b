#ifndef MSD_VO_TEST_DATASET_SCENE_GEOMETRY_H
#define MSD_VO_TEST_DATASET_SCENE_GEOMETRY_H

#include "msd_vo/core/stereo_camera.h"
#include "msd_vo/dataset/synthetic_world.h"

#include <Eigen/Geometry>

#include <cmath>
#include <optional>

namespace msd_vo
{
namespace test
{

/// The scene point the pixel (u, v) of a camera at @p T_world_camera sees (the ray through the
/// pixel's centre, as the renderer casts it); none when the ray leaves the scene.
inline std::optional<SyntheticWorld::Hit> castThroughPixel(const SyntheticWorld& world, const StereoCamera& camera,
                                                           const Eigen::Isometry3d& T_world_camera, int u, int v)
{
  const Eigen::Vector3d ray =
      T_world_camera.linear() * Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
  return world.intersect(T_world_camera.translation(), ray);
}

/// Whether @p point is the first surface a ray from @p origin meets (not occluded).
inline bool seenFrom(const SyntheticWorld& world, const Eigen::Vector3d& origin, const Eigen::Vector3d& point)
{
  const double distance = (point - origin).norm();
  const auto seen = world.intersect(origin, point - origin);
  return seen && std::abs(seen->distance - distance) <= 1e-6 * distance + 1e-6;
}

/// Whether two hits lie on the same flat face of one primitive (or both on the ground).
inline bool sameSurface(const SyntheticWorld::Hit& a, const SyntheticWorld::Hit& b)
{
  return a.primitive == b.primitive && a.normal.isApprox(b.normal);
}

}  // namespace test
}  // namespace msd_vo

#endif  // MSD_VO_TEST_DATASET_SCENE_GEOMETRY_H
