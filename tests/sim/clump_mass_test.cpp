// Mass properties of sphere unions: closed forms (sphere, two-sphere lens) and the line quadrature.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "sim/clump/clump_template.hpp"
#include "sim/clump/mass_properties.hpp"

namespace {
using namespace tx::sim::clump;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kRho = 2650;

double sphere_volume(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }

/// Sum of separate spheres by the parallel-axis theorem (independent of the lens code).
MassProperties parallel_axis(const std::vector<Member>& ms, double rho) {
  MassProperties p;
  for (const Member& s : ms) {
    p.mass += rho * sphere_volume(s.radius);
    p.centre += rho * sphere_volume(s.radius) * s.centre;
  }
  p.centre /= p.mass;
  for (const Member& s : ms) {
    const double m = rho * sphere_volume(s.radius);
    const Vector3d d = s.centre - p.centre;
    p.inertia += 0.4 * m * s.radius * s.radius * Matrix3d::Identity() +
                 m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
  return p;
}

/// Lens volume of two spheres at distance d (MathWorld, Sphere-Sphere Intersection, eq. 16).
double lens_volume(double r1, double r2, double d) {
  return M_PI * std::pow(r1 + r2 - d, 2) * (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r1 * r2 - 3 * r1 * r1) /
         (12 * d);
}

double rel_err(const VolumeMoments& a, const VolumeMoments& ref) {
  const double v = std::abs(a.volume - ref.volume) / ref.volume;
  const Matrix3d ja = inertia_per_density(a), jr = inertia_per_density(ref);
  const double c = (a.first / a.volume - ref.first / ref.volume).norm() / std::cbrt(ref.volume);
  return std::max({v, (ja - jr).norm() / jr.norm(), c});
}

TEST(ClumpMass, SphereInertiaIsTwoFifthsMR2) {
  const Member s{Vector3d(0.3, -0.2, 1.1), 0.7};
  const MassProperties p = mass_properties(union_moments({s}), kRho);
  const double m = kRho * sphere_volume(0.7);
  EXPECT_NEAR(p.mass, m, 1e-12 * m);
  EXPECT_NEAR((p.centre - s.centre).norm(), 0, 1e-14);
  EXPECT_LT((p.inertia - 0.4 * m * 0.49 * Matrix3d::Identity()).norm(), 1e-12 * 0.4 * m * 0.49);
}

TEST(ClumpMass, TwoSpheresSeparateOrTouchingFollowParallelAxes) {
  const double r1 = 1.0, r2 = 0.6;
  const Vector3d e = Vector3d(1, 2, -0.5).normalized();
  for (double d : {r1 + r2, 1.3 * (r1 + r2), 5.0}) {
    const std::vector<Member> ms{{Vector3d(0.1, 0.2, 0.3), r1}, {Vector3d(0.1, 0.2, 0.3) + d * e, r2}};
    const MassProperties p = mass_properties(union_moments(ms), kRho), ref = parallel_axis(ms, kRho);
    EXPECT_NEAR(p.mass, ref.mass, 1e-12 * ref.mass) << d;
    EXPECT_LT((p.centre - ref.centre).norm(), 1e-12) << d;
    EXPECT_LT((p.inertia - ref.inertia).norm(), 1e-11 * ref.inertia.norm()) << d;
  }
}

TEST(ClumpMass, TwoSpheresOverlapMatchesLensVolumeAndConvergedQuadrature) {
  const double r1 = 1.0, r2 = 0.6;
  for (double d : {0.45, 0.7, 1.0, 1.3, 1.55}) {
    const std::vector<Member> ms{{Vector3d(0, 0, 0), r1}, {Vector3d(d, 0.2 * d, -0.1 * d), r2}};
    const double dd = ms[1].centre.norm();
    const VolumeMoments exact = union_moments(ms);
    const double v = sphere_volume(r1) + sphere_volume(r2) - lens_volume(r1, r2, dd);
    EXPECT_NEAR(exact.volume, v, 1e-12 * v) << d;
    // an independent path: the quadrature, converged, agrees to its error
    EXPECT_LT(rel_err(union_moments_quadrature(ms, 256), exact), 4e-6) << d;
    // the union's COM lies on the axis between the centres, its inertia is axisymmetric
    const MassProperties p = mass_properties(exact, kRho);
    const Vector3d e = ms[1].centre / dd;
    EXPECT_LT((p.centre - p.centre.dot(e) * e).norm(), 1e-13) << d;
    const PrincipalAxes pa = principal_axes(p.inertia);
    EXPECT_NEAR(std::abs(pa.axes.col(0).dot(e)), 1.0, 1e-10) << d;  // smallest moment about the axis
    EXPECT_NEAR(pa.moments[1], pa.moments[2], 1e-10 * pa.moments[2]) << d;
  }
}

TEST(ClumpMass, TwoSphereLimitsAreContinuous) {
  const double r1 = 1.0, r2 = 0.6, eps = 1e-7;
  const auto at = [&](double d) { return union_moments({{Vector3d::Zero(), r1}, {Vector3d(0, 0, d), r2}}); };
  const VolumeMoments big = sphere_moments({Vector3d::Zero(), r1});
  // just inside contact: the separate spheres less a lens of O(eps^2); just outside
  // containment: the larger sphere plus a cap of O(eps^2)
  VolumeMoments apart = sphere_moments({Vector3d::Zero(), r1});
  apart += sphere_moments({Vector3d(0, 0, r1 + r2 - eps), r2});
  EXPECT_LT(rel_err(at(r1 + r2 - eps), apart), 1e-12);
  EXPECT_LT(rel_err(at(r1 - r2 + eps), big), 1e-12);
  EXPECT_LT(rel_err(at(0.0), big), 1e-14);      // d = 0: the larger sphere
  EXPECT_LT(rel_err(at(r1 - r2), big), 1e-14);  // internally tangent: still the larger one
  // equal spheres at d = 0: one sphere
  EXPECT_LT(rel_err(union_moments({{Vector3d::Zero(), r1}, {Vector3d::Zero(), r1}}), big), 1e-14);
}

TEST(ClumpMass, QuadratureErrorFallsWithResolutionOnTwoSpheres) {
  const std::vector<Member> ms{{Vector3d(0, 0, 0), 1.0}, {Vector3d(0.8, 0.5, 0.3), 0.7}};
  const VolumeMoments exact = two_sphere_union_moments(ms[0], ms[1]);
  double prev = INFINITY, prev_grid = INFINITY;
  for (int n : {16, 32, 64, 128, 256}) {
    const double e = rel_err(union_moments_quadrature(ms, n), exact), g = rel_err(union_moments_grid(ms, n), exact);
    EXPECT_LT(e, 0.6 * prev) << n;       // converges
    EXPECT_LT(g, 0.5 * prev_grid) << n;  // one grid: ~ n^-1.5
    if (n >= 64) {
      EXPECT_LT(e, 0.1 * g) << n;  // the extrapolation gains an order of magnitude or more
    }
    prev = e;
    prev_grid = g;
  }
  EXPECT_LT(prev, 3e-6);
}

std::vector<Member> five_spheres() {
  return {{Vector3d(0, 0, 0), 1.0},
          {Vector3d(0.9, 0.3, 0.1), 0.7},
          {Vector3d(-0.6, 0.8, -0.2), 0.6},
          {Vector3d(0.2, -0.7, 0.6), 0.5},
          {Vector3d(1.5, 0.6, -0.4), 0.4}};
}

TEST(ClumpMass, QuadratureConvergesOnAManySphereUnion) {
  const std::vector<Member> ms = five_spheres();
  const VolumeMoments ref = union_moments_quadrature(ms, 1024);  // converged: error ~ 2e-7
  double prev = INFINITY;
  for (int n : {32, 64, 128, 256}) {
    const double e = rel_err(union_moments_quadrature(ms, n), ref);
    EXPECT_LT(e, 0.6 * prev) << n;
    prev = e;
  }
  EXPECT_LT(prev, 3e-6);
  // the union is smaller than the sum of the members and larger than the biggest
  EXPECT_LT(ref.volume, parallel_axis(ms, 1).mass);
  EXPECT_GT(ref.volume, sphere_volume(1.0));
}

TEST(ClumpMass, ConcentricSpheresAreTheLargest) {
  const std::vector<Member> ms{
      {Vector3d(0.2, 0.1, 0), 0.5}, {Vector3d(0.2, 0.1, 0), 1.0}, {Vector3d(0.2, 0.1, 0), 0.8}};
  const VolumeMoments big = sphere_moments(ms[1]);
  EXPECT_LT(rel_err(union_moments(ms), big), 1e-14);  // contained members dropped: exact
  EXPECT_LT(rel_err(union_moments_quadrature(ms, 256), big), 3e-6);
}

TEST(ClumpMass, TemplateIsInThePrincipalFrameAndRotationInvariant) {
  const std::vector<Member> ms = five_spheres();
  TemplateFrame f;
  const ClumpTemplate t = make_template("five", ms, 256, &f);
  ASSERT_EQ(t.members.size(), ms.size());
  EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-12);
  // the members in the body frame: centroid at the origin, inertia diagonal = the moments
  const VolumeMoments b = union_moments(t.members, 256);
  EXPECT_LT((b.first / b.volume).norm(), 3e-6 * std::cbrt(b.volume));  // the quadrature's error, other grid
  const Matrix3d j = inertia_per_density(b);
  EXPECT_LT((j - Matrix3d(t.inertia.asDiagonal())).norm(), 3e-6 * t.inertia.norm());
  EXPECT_LE(t.inertia[0], t.inertia[1]);
  EXPECT_LE(t.inertia[1], t.inertia[2]);
  // rotating and translating the input leaves volume and principal moments unchanged
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  std::vector<Member> moved = ms;
  for (Member& m : moved) m.centre = rot * m.centre + Vector3d(3, -1, 2);
  const ClumpTemplate u = make_template("moved", moved, 256);
  EXPECT_NEAR(u.volume, t.volume, 3e-6 * t.volume);
  EXPECT_LT((u.inertia - t.inertia).norm(), 3e-6 * t.inertia.norm());
  // scaling: V ~ s^3, J ~ s^5, d_eq ~ s
  const ClumpTemplate s = t.scaled(2.0);
  EXPECT_NEAR(s.volume, 8 * t.volume, 1e-12 * s.volume);
  EXPECT_NEAR(s.inertia[2], 32 * t.inertia[2], 1e-12 * s.inertia[2]);
  EXPECT_NEAR(s.equivalent_diameter(), 2 * t.equivalent_diameter(), 1e-12);
}

TEST(ClumpMass, BadMembersAreInputErrors) {
  EXPECT_THROW(union_moments({}), tx::InputError);
  EXPECT_THROW(union_moments({{Vector3d::Zero(), -1.0}}), tx::InputError);
  EXPECT_THROW(union_moments({{Vector3d(NAN, 0, 0), 1.0}}), tx::InputError);
  EXPECT_THROW(union_moments_quadrature({{Vector3d::Zero(), 1.0}}, 2), tx::InputError);
}

}  // namespace
