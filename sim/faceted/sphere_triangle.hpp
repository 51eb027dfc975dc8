#pragma once
/// \file Sphere-triangle contact geometry and the Hertz law for grain-facet contacts
/// (reference/dem-physics.md sections 1.1, 1.2 and 1.5).
#include <Eigen/Core>

namespace tx::sim::faceted {

/// Voronoi region of a triangle (a, b, c) holding the closest point.
enum class TriangleRegion : int { face = 0, edge_ab, edge_bc, edge_ca, vertex_a, vertex_b, vertex_c };

struct ClosestPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< m, closest point on the triangle
  Eigen::Vector3d bary = Eigen::Vector3d::Zero();   ///< barycentric coordinates of point (sum 1, all >= 0)
  TriangleRegion region = TriangleRegion::face;
};

/// Closest point of triangle (a, b, c) to p by Voronoi-region tests (Ericson, Real-Time
/// Collision Detection, sect. 5.1.5). A point exactly on an edge or vertex boundary is
/// classified as that edge or vertex, never as the face.
ClosestPoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

/// Effective modulus E* (Pa): 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2.
double effective_modulus(double e1, double nu1, double e2, double nu2);

/// Hertz normal force (N) of a sphere of radius `radius` (m) against a flat surface:
/// F = (4/3) E* sqrt(R) delta^(3/2); 0 for delta <= 0.
double hertz_force(double effective_modulus, double radius, double overlap);

/// Hertz tangent stiffness dF/ddelta = 2 E* sqrt(R delta) (N/m).
double hertz_stiffness(double effective_modulus, double radius, double overlap);

}  // namespace tx::sim::faceted
