// Faceted membrane pressed by the confining fluid onto a fixed "sample" of overlapping support
// spheres (no DEM driver): the E_m x p matrix must settle without blow-up or inverted facets
// (hoop compression makes facets wrinkle/slack), and on the settled frame the membrane's
// virial balance (paper Eq. 5, membrane free body) closes exactly with the resultant term and
// within 2 % of p without it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "sim/faceted/membrane_faceted.hpp"

namespace {

using tx::sim::faceted::FacetedMembrane;

struct Case {
  double youngs_modulus;  // Pa
  double pressure;        // Pa
};

class MembraneStability : public testing::TestWithParam<Case> {};

Eigen::Matrix3d virial(const tx::ForceSet& g, bool use_branch) {
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < g.force.cols(); ++k)
    s += g.force.col(k) * (use_branch ? g.branch.col(k) : g.point.col(k)).transpose();
  return s;
}

double radial(const Eigen::Matrix3d& s) { return 0.5 * (s(0, 0) + s(1, 1)); }

TEST_P(MembraneStability, SettlesOnFixedSpheresAndClosesTheMembraneBalance) {
  const Case c = GetParam();
  const double r0 = 0.019, h = 0.076;
  tx::sim::MembraneSceneParams par;
  par.youngs_modulus = c.youngs_modulus;
  par.layers = 12;
  par.nodes_per_layer = 20;
  par.local_damping = 0.3;
  // grain-membrane contact damping 2 zeta sqrt(S_n m*), zeta = -beta(e) = 0.3
  const double beta = -0.3;
  const tx::sim::contact::ContactLaw con = tx::sim::contact::HertzMindlin::make(
      70e9, 0.2, c.youngs_modulus, 0.3, 0, std::exp(beta * std::numbers::pi / std::sqrt(1 - beta * beta)));
  FacetedMembrane m(par, tx::sim::MembraneGeometry{r0, 0, h}, con);

  // Support: rings of spheres (radius 3 mm, at most 1.3 r apart) 0.2 mm inside the membrane,
  // from platen to platen.
  const double rs = 3e-3, rc = r0 - rs - 0.2e-3, gap = 1.3 * rs;
  const int per_ring = static_cast<int>(std::ceil(2 * std::numbers::pi * rc / gap));
  const int rings = static_cast<int>(std::ceil(h / gap)) + 1;
  const double dz = h / (rings - 1);
  tx::Matrix3X x(3, per_ring * rings);
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < per_ring; ++i) {
      const double th = 2 * std::numbers::pi * (i + 0.5 * (j % 2)) / per_ring;
      x.col(j * per_ring + i) << rc * std::cos(th), rc * std::sin(th), j * dz;
    }
  tx::Matrix3X v = tx::Matrix3X::Zero(3, x.cols()), f = tx::Matrix3X::Zero(3, x.cols());
  Eigen::VectorXd r = Eigen::VectorXd::Constant(x.cols(), rs);
  const double grain_mass = 2650 * 4.0 / 3.0 * std::numbers::pi * rs * rs * rs;

  const tx::sim::PlatensRef pl{0, h, 0, 0};
  m.set_pressure(c.pressure);
  double dt = m.critical_timestep(grain_mass, rs), dt_min = dt;
  int steps = 0;
  const int max_steps = 6000;
  double res_ratio = 1;
  for (; steps < max_steps;) {
    // As a driver should: re-evaluate the limit as contacts build up.
    dt = m.critical_timestep(grain_mass, rs);
    dt_min = std::min(dt, dt_min);
    for (int k = 0; k < 250; ++k, ++steps) {
      m.advance_positions(dt, pl);
      f.setZero();
      m.compute_forces(tx::sim::GrainsRef{x, v, r, f}, pl);
      m.advance_velocities(dt);
    }
    ASSERT_TRUE(m.node_position().allFinite()) << "blow-up at step " << steps;
    // Quasi-static: net force on the free nodes small against the pressure load per node.
    const double load = c.pressure * 2 * std::numbers::pi * r0 * h / m.node_position().cols();
    res_ratio = m.node_resultant().colwise().norm().maxCoeff() / load;
    if (res_ratio < 1e-5) break;
  }
  tx::Frame fr;
  m.record(fr);
  const double vol = m.enclosed_volume();
  const Eigen::Matrix3d w2 = virial(*fr.group(tx::ForceGroup::membrane_grain), false);
  const Eigen::Matrix3d w4 = virial(*fr.group(tx::ForceGroup::oring), false);
  const Eigen::Matrix3d w5 = virial(*fr.group(tx::ForceGroup::fluid_membrane), false);
  const Eigen::Matrix3d w6 = virial(*fr.group(tx::ForceGroup::membrane_internal), true);
  Eigen::Matrix3d wres = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < m.node_position().cols(); ++k)
    wres += fr.membrane_resultant->col(k) * m.node_position().col(k).transpose();
  // Membrane free body: sum of every force on its nodes (x) position = resultant term.
  const Eigen::Matrix3d balance = w5 - w2 + w4 - w6;
  const double pv = c.pressure * vol;
  const double quasi_static = std::abs(radial(balance)) / pv;
  std::map<std::string, double> diag;
  m.diagnostics(diag);
  std::printf(
      "[stability] E_m = %.3g Pa, p = %.3g Pa: dt = %.3g s (min %.3g), %d steps, %zu contacts, max "
      "|res|/load %.2g, radial closure without resultant %.2e p, sigma_rad(2) = %.4f p; principal strain "
      "%.3g..%.3g, wrinkled %.2f, slack %.2f\n",
      c.youngs_modulus, c.pressure, dt, dt_min, steps, fr.group(tx::ForceGroup::membrane_grain)->size(), res_ratio,
      quasi_static, -radial(w2) / pv, diag["membrane_min_strain"], diag["membrane_max_strain"],
      diag["membrane_wrinkled_fraction"], diag["membrane_slack_fraction"]);
  EXPECT_LT((balance - wres).norm() / pv, 1e-9);  // exact identity of the recorded groups
  EXPECT_LT(res_ratio, 1e-3);                     // settled
  EXPECT_LT(quasi_static, 0.02);                  // paper Eq. 5 closure on a quasi-static frame
  EXPECT_EQ(m.inverted_facets(), 0);
  EXPECT_GT(fr.group(tx::ForceGroup::membrane_grain)->size(), 0u);
  // The spheres carry the pressure: the radial stress of group (2) on them is of order p (less
  // where the O-rings take a part, more where membrane tension wraps the spheres).
  EXPECT_GT(-radial(w2) / pv, 0.5);
  EXPECT_LT(-radial(w2) / pv, 2.0);
}

INSTANTIATE_TEST_SUITE_P(EmByPressure, MembraneStability,
                         testing::Values(Case{0.1e6, 10e3}, Case{1.4e6, 10e3}, Case{1.4e6, 60e3}, Case{1.4e6, 300e3},
                                         Case{100e6, 10e3}, Case{100e6, 1e6}));

}  // namespace
