#pragma once
/// \file The convex hull of a point set as half-spaces n . x <= d (unit outward normals), with
/// its volume and area. The only translation unit of the clump code that includes CGAL
/// (convex_hull_3, Polygon_mesh_processing volume and area); compiled into its own small
/// target so that CGAL's -frounding-math does not reach the rest of tx::sim.
#include <Eigen/Core>
#include <vector>

namespace tx::sim::clump {

struct ConvexPolyhedron {
  std::vector<Eigen::Vector3d> normals;  ///< unit, outward, one per hull face
  std::vector<double> offsets;           ///< d of n . x <= d (m)
  std::vector<Eigen::Vector3d> vertices;
  double volume = 0;  ///< m3
  double area = 0;    ///< m2
  /// Distance (m) from an inside point to the nearest face (the largest inscribed sphere centred
  /// there); negative outside.
  double inner_distance(const Eigen::Vector3d& x) const;
};

/// Throws InputError("", ...) for fewer than 4 points or a degenerate (flat) hull.
ConvexPolyhedron convex_hull(const std::vector<Eigen::Vector3d>& points);

}  // namespace tx::sim::clump
