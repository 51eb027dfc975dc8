// Hertz normal force of the driver's kernels against F = 4/3 E* sqrt(R*) delta^1.5.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/dem_system.hpp"
#include "sim/contact/hertz_mindlin.hpp"

namespace {
using tx::sim::DemSystem;
using PairLaw = tx::sim::contact::HertzMindlin;

DemSystem two_spheres(double r1, double r2, double overlap, const PairLaw& law) {
  DemSystem d;
  DemSystem::Config c;
  c.grain_grain = law;
  c.grain_platen = law;
  c.skin = 1e-4;
  c.bottom_platen = c.top_platen = false;
  d.set_config(c);
  tx::Matrix3X x(3, 2);
  x.col(0) = Eigen::Vector3d(1e-3, -2e-3, 3e-3);
  // along a skew direction, so all three components take part
  const Eigen::Vector3d n = Eigen::Vector3d(1, 2, -0.5).normalized();
  x.col(1) = x.col(0) + (r1 + r2 - overlap) * n;
  Eigen::VectorXd r(2), m(2);
  r << r1, r2;
  m << 1e-5, 2e-5;
  d.set_grains(x, r, m);
  return d;
}

TEST(HertzMindlin, TwoSphereForceMatchesHertz) {
  const double e = 70e9, nu = 0.2;
  const PairLaw law = PairLaw::make(e, nu, e, nu, 0.2, 1.0);
  EXPECT_NEAR(law.e_star, e / (2 * (1 - nu * nu)), 1e-3);
  for (double overlap : {1e-7, 1e-6, 2.5e-5}) {
    const double r1 = 0.85e-3, r2 = 0.6e-3;
    DemSystem d = two_spheres(r1, r2, overlap, law);
    d.compute_forces(1e-7);
    const double rstar = r1 * r2 / (r1 + r2);
    // the kernel sees the overlap of the stored positions; compare the law at that overlap
    const double seen = r1 + r2 - (d.position.col(0) - d.position.col(1)).norm();
    EXPECT_NEAR(seen, overlap, 1e-18 + 1e-15 * overlap);
    const double expected = 4.0 / 3.0 * law.e_star * std::sqrt(rstar) * std::pow(seen, 1.5);
    EXPECT_NEAR(d.force.col(1).norm(), expected, 1e-12 * expected) << overlap;
    EXPECT_NEAR((d.force.col(0) + d.force.col(1)).norm(), 0.0, 1e-12 * expected);
    EXPECT_NEAR(tx::sim::hertz_normal_force(law.e_star, rstar, overlap), expected, 1e-12 * expected);
  }
}

TEST(HertzMindlin, SpherePlatenForceMatchesHertz) {
  const PairLaw law = PairLaw::make(70e9, 0.2, 210e9, 0.3, 0.0, 1.0);
  EXPECT_NEAR(law.e_star, 1.0 / ((1 - 0.04) / 70e9 + (1 - 0.09) / 210e9), 1e-3);
  DemSystem d;
  DemSystem::Config c;
  c.grain_grain = law;
  c.grain_platen = law;
  c.skin = 1e-4;
  d.set_config(c);
  const double r = 0.85e-3, overlap = 3e-6;
  tx::Matrix3X x(3, 2);
  x.col(0) = Eigen::Vector3d(0, 0, r - overlap);            // on the bottom platen (z = 0)
  x.col(1) = Eigen::Vector3d(0.01, 0, 0.02 - r + overlap);  // under the top platen (z = 0.02)
  Eigen::VectorXd rad(2), m(2);
  rad << r, r;
  m << 1e-5, 1e-5;
  d.set_grains(x, rad, m);
  d.bottom_z = 0;
  d.top_z = 0.02;
  d.compute_forces(1e-7, true);
  const double seen0 = r - d.position(2, 0), seen1 = r - (0.02 - d.position(2, 1));
  const double expected = 4.0 / 3.0 * law.e_star * std::sqrt(r) * std::pow(seen0, 1.5);
  const double expected1 = 4.0 / 3.0 * law.e_star * std::sqrt(r) * std::pow(seen1, 1.5);
  const double tol = 1e-12 * expected;
  EXPECT_NEAR(seen1, overlap, 1e-15 * 0.02);
  EXPECT_NEAR(d.force(2, 0), expected, tol);
  EXPECT_NEAR(d.force(2, 1), -expected1, 1e-12 * expected1);
  EXPECT_NEAR(d.bottom_force.z(), -expected, tol);  // grains push the bottom platen down
  EXPECT_NEAR(d.top_force.z(), expected1, 1e-12 * expected1);
  tx::ForceSet g1;
  d.platen_grain_forces(g1);
  ASSERT_EQ(g1.size(), 2u);
  EXPECT_EQ(g1.other[0], 0);
  EXPECT_EQ(g1.other[1], 1);
  // contact point: grain centre minus (r - delta/2) along the platen normal
  EXPECT_NEAR(g1.point(2, 0), (r - overlap) - (r - overlap / 2), 1e-15);
}

TEST(HertzMindlin, RestitutionBetaAndRayleigh) {
  // beta(e) = ln e / sqrt(ln^2 e + pi^2); e = 1 gives no damping
  EXPECT_EQ(tx::sim::restitution_beta(1.0), 0.0);
  EXPECT_NEAR(tx::sim::restitution_beta(0.5), std::log(0.5) / std::sqrt(std::log(0.5) * std::log(0.5) + M_PI * M_PI),
              1e-15);
  // reference/lammps/README: T_R = 8.85e-7 s for d = 1.7 mm, rho 2650, E 70 GPa, nu 0.2
  EXPECT_NEAR(tx::sim::rayleigh_time(0.85e-3, 2650, 70e9, 0.2), 8.85e-7, 0.01e-7);
}

}  // namespace
