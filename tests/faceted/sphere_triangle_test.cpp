// Sphere-triangle closest point (face, edge and vertex regions) and the Hertz law.
#include "sim/faceted/sphere_triangle.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using tx::sim::faceted::ClosestPoint;
using tx::sim::faceted::TriangleRegion;
using tx::sim::faceted::closest_point_on_triangle;

const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);

void expect_point(const ClosestPoint& cp, const Eigen::Vector3d& want, TriangleRegion region) {
  EXPECT_EQ(cp.region, region);
  EXPECT_LT((cp.point - want).norm(), 1e-14);
  // Barycentrics reproduce the point and sum to one.
  EXPECT_LT((cp.bary[0] * a + cp.bary[1] * b + cp.bary[2] * c - cp.point).norm(), 1e-14);
  EXPECT_NEAR(cp.bary.sum(), 1, 1e-15);
  EXPECT_GE(cp.bary.minCoeff(), 0);
}

TEST(SphereTriangle, ClosestPointInEachRegion) {
  expect_point(closest_point_on_triangle({0.5, 0.5, 0.7}, a, b, c), {0.5, 0.5, 0}, TriangleRegion::face);
  expect_point(closest_point_on_triangle({1, -0.5, 0.3}, a, b, c), {1, 0, 0}, TriangleRegion::edge_ab);
  expect_point(closest_point_on_triangle({-0.4, 1.5, -0.3}, a, b, c), {0, 1.5, 0}, TriangleRegion::edge_ca);
  // Beyond the hypotenuse x + y = 2: projection onto it.
  expect_point(closest_point_on_triangle({1.5, 1.5, 0.1}, a, b, c), {1, 1, 0}, TriangleRegion::edge_bc);
  expect_point(closest_point_on_triangle({-1, -1, 1}, a, b, c), {0, 0, 0}, TriangleRegion::vertex_a);
  expect_point(closest_point_on_triangle({3, -0.5, 0}, a, b, c), {2, 0, 0}, TriangleRegion::vertex_b);
  expect_point(closest_point_on_triangle({-0.1, 3, 0.2}, a, b, c), {0, 2, 0}, TriangleRegion::vertex_c);
}

TEST(SphereTriangle, PointAboveAnEdgeIsAnEdgeContact) {
  // Exactly above edge ab: counted as the edge (owned once), not as a face contact.
  const ClosestPoint cp = closest_point_on_triangle({0.7, 0, 0.5}, a, b, c);
  EXPECT_EQ(cp.region, TriangleRegion::edge_ab);
  EXPECT_NEAR(cp.bary[1], 0.35, 1e-15);
}

TEST(SphereTriangle, EffectiveModulusAndHertzForce) {
  using namespace tx::sim::faceted;
  // Same material: E* = E / (2 (1 - nu^2)).
  EXPECT_NEAR(effective_modulus(70e9, 0.2, 70e9, 0.2), 70e9 / (2 * 0.96), 1e-3);
  const double es = effective_modulus(1.4e6, 0.3, 70e9, 0.2);
  EXPECT_NEAR(es, 1 / (0.91 / 1.4e6 + 0.96 / 70e9), 1e-6);
  const double r = 0.85e-3, d = 1e-4;
  EXPECT_NEAR(hertz_force(es, r, d), 4.0 / 3.0 * es * std::sqrt(r) * std::pow(d, 1.5), 1e-15);
  EXPECT_EQ(hertz_force(es, r, -1e-5), 0);
  // Tangent stiffness is the derivative of the force.
  const double h = 1e-9;
  EXPECT_NEAR(hertz_stiffness(es, r, d), (hertz_force(es, r, d + h) - hertz_force(es, r, d - h)) / (2 * h),
              1e-6 * hertz_stiffness(es, r, d));
}

}  // namespace
