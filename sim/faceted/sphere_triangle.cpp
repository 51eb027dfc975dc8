#include "sim/faceted/sphere_triangle.hpp"

#include <cmath>

namespace tx::sim::faceted {

ClosestPoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  ClosestPoint out;
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    out.point = a;
    out.bary = Eigen::Vector3d(1, 0, 0);
    out.region = TriangleRegion::vertex_a;
    return out;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    out.point = b;
    out.bary = Eigen::Vector3d(0, 1, 0);
    out.region = TriangleRegion::vertex_b;
    return out;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    out.point = a + v * ab;
    out.bary = Eigen::Vector3d(1 - v, v, 0);
    out.region = TriangleRegion::edge_ab;
    return out;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    out.point = c;
    out.bary = Eigen::Vector3d(0, 0, 1);
    out.region = TriangleRegion::vertex_c;
    return out;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    out.point = a + w * ac;
    out.bary = Eigen::Vector3d(1 - w, 0, w);
    out.region = TriangleRegion::edge_ca;
    return out;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    out.point = b + w * (c - b);
    out.bary = Eigen::Vector3d(0, 1 - w, w);
    out.region = TriangleRegion::edge_bc;
    return out;
  }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  out.point = a + ab * v + ac * w;
  out.bary = Eigen::Vector3d(1 - v - w, v, w);
  out.region = TriangleRegion::face;
  return out;
}

double effective_modulus(double e1, double nu1, double e2, double nu2) {
  return 1.0 / ((1 - nu1 * nu1) / e1 + (1 - nu2 * nu2) / e2);
}

double hertz_force(double effective_modulus, double radius, double overlap) {
  if (overlap <= 0) return 0;
  return 4.0 / 3.0 * effective_modulus * std::sqrt(radius) * overlap * std::sqrt(overlap);
}

double hertz_stiffness(double effective_modulus, double radius, double overlap) {
  if (overlap <= 0) return 0;
  return 2 * effective_modulus * std::sqrt(radius * overlap);
}

}  // namespace tx::sim::faceted
