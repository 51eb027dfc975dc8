// Eqs. 4-6 on synthetic frames in exact static equilibrium, and the residual of a perturbed force.
#include "corrections/decomp_frame.hpp"

#include <gtest/gtest.h>

#include <random>

#include "test_frames.hpp"

namespace tx::corrections {
namespace {

using test::push;

/// Grains and a membrane with random forces of all six groups, every body balanced:
/// group (1) closes each grain's balance, group (4) each membrane node's. The reaction of a
/// membrane->grain contact acts on three nodes with the barycentric weights of its contact
/// point (as a faceted membrane distributes it), so it acts "at the contact point".
struct EquilibriumScene {
  Frame frame;
  RunMeta meta;
  FrameGeometry geo;
};

EquilibriumScene equilibrium_scene(unsigned seed, bool bonded = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> w(0.05, 1.0);
  auto vec = [&](double s) { return Eigen::Vector3d(s * u(rng), s * u(rng), s * u(rng)); };
  const int ng = 40, nm = 30;
  EquilibriumScene sc;
  Frame& f = sc.frame;
  f.grains.position.resize(3, ng);
  for (int i = 0; i < ng; ++i) f.grains.position.col(i) = vec(0.02) + Eigen::Vector3d(0, 0, 0.04);
  f.grains.radius = Eigen::VectorXd::Constant(ng, 1e-3);
  f.grains.mass = Eigen::VectorXd::Constant(ng, 1e-5);
  f.grains.velocity = Matrix3X::Zero(3, ng);
  MembraneState m;
  m.node_position.resize(3, nm);
  for (int i = 0; i < nm; ++i) m.node_position.col(i) = vec(0.025) + Eigen::Vector3d(0, 0, 0.04);
  m.node_ring.assign(nm, -1);
  if (bonded) m.kind = MembraneKind::bonded;
  f.membrane = m;
  Matrix3X fg = Matrix3X::Zero(3, ng), fm = Matrix3X::Zero(3, nm);
  ForceSet g1, g2, g3, g4, g5, g6;
  std::uniform_int_distribution<int> pick_g(0, ng - 1), pick_m(0, nm - 1);
  for (int c = 0; c < 120; ++c) {
    const int i = pick_g(rng);
    int j = pick_g(rng);
    if (j == i) j = (i + 1) % ng;
    const Eigen::Vector3d F = vec(10.0);
    const Eigen::Vector3d l = f.grains.position.col(j) - f.grains.position.col(i);
    push(g3, F, f.grains.position.col(i) + 0.5 * l, i, j, &l);
    fg.col(i) += F;
    fg.col(j) -= F;
  }
  for (int c = 0; c < 50 && bonded; ++c) {
    // bonded spheres: the reaction acts on one sphere, at its centre; contact point on its surface
    const int i = pick_g(rng), a = pick_m(rng);
    const Eigen::Vector3d x = m.node_position.col(a) + 8e-4 * vec(1.0).normalized();
    const Eigen::Vector3d F = vec(5.0);
    push(g2, F, x, i, a);
    fg.col(i) += F;
    fm.col(a) -= F;
  }
  for (int c = 0; c < 50 && !bonded; ++c) {
    const int i = pick_g(rng);
    const int a = pick_m(rng), b = (a + 1) % nm, cc = (a + 2) % nm;
    Eigen::Vector3d wts(w(rng), w(rng), w(rng));
    wts /= wts.sum();
    const Eigen::Vector3d x =
        wts(0) * m.node_position.col(a) + wts(1) * m.node_position.col(b) + wts(2) * m.node_position.col(cc);
    const Eigen::Vector3d F = vec(5.0);
    push(g2, F, x, i, a);
    fg.col(i) += F;
    fm.col(a) -= wts(0) * F;
    fm.col(b) -= wts(1) * F;
    fm.col(cc) -= wts(2) * F;
  }
  for (int c = 0; c < 60; ++c) {
    const int i = pick_m(rng);
    int j = pick_m(rng);
    if (j == i) j = (i + 1) % nm;
    const Eigen::Vector3d F = vec(3.0);
    const Eigen::Vector3d l = m.node_position.col(j) - m.node_position.col(i);
    push(g6, F, m.node_position.col(i) + 0.5 * l, i, j, &l);
    fm.col(i) += F;
    fm.col(j) -= F;
  }
  for (int i = 0; i < nm; ++i) {
    const Eigen::Vector3d F5 = vec(2.0);
    push(g5, F5, m.node_position.col(i), i, -1);
    fm.col(i) += F5;
  }
  for (int i = 0; i < ng; ++i) {  // platen forces close each grain's balance
    push(g1, -fg.col(i), f.grains.position.col(i) + vec(1e-3), i, i % 2);
  }
  for (int i = 0; i < nm; ++i) push(g4, -fm.col(i), m.node_position.col(i), i, i % 2);
  f.groups = {{ForceGroup::platen_grain, g1}, {ForceGroup::membrane_grain, g2}, {ForceGroup::grain_grain, g3},
              {ForceGroup::oring, g4},        {ForceGroup::fluid_membrane, g5}, {ForceGroup::membrane_internal, g6}};
  f.grain_resultant = Matrix3X::Zero(3, ng);
  f.membrane_resultant = Matrix3X::Zero(3, nm);
  sc.meta.confining_pressure = 50e3;
  sc.geo.height = 0.08;
  sc.geo.volume = 1e-4;
  return sc;
}

double scale_of(const FrameDecomposition& d) {
  double s = 0;
  for (const auto& [g, t] : d.boundary) s = std::max(s, t.cwiseAbs().maxCoeff());
  for (const auto& [g, t] : d.internal) s = std::max(s, t.cwiseAbs().maxCoeff());
  return s;
}

TEST(DecomposeFrame, ExactEquilibriumClosesEqs456ToRoundOff) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const EquilibriumScene sc = equilibrium_scene(seed);
    const FrameDecomposition d = decompose_frame(sc.frame, sc.meta, sc.geo);
    const double s = scale_of(d);
    ASSERT_GT(s, 1e3);  // the terms are large ...
    ASSERT_TRUE(d.eq4.residual && d.eq5.residual && d.eq6.residual);
    EXPECT_LT(d.eq4.residual_norm / s, 1e-13) << "seed " << seed;  // ... and the residuals round-off
    EXPECT_LT(d.eq5.residual_norm / s, 1e-13) << "seed " << seed;
    EXPECT_LT(d.eq6.residual_norm / s, 1e-13) << "seed " << seed;
    EXPECT_NEAR(d.eq6.residual_fraction, d.eq6.residual_norm / 50e3, 1e-30);
    // Eq. 6 = Eq. 4 - Eq. 5; its left side is +raw/V (applied minus transmitted), so in Pa
    // its residual is res5 - res4.
    EXPECT_LT(test::rel(*d.eq6.residual, *d.eq5.residual - *d.eq4.residual, s), 1e-13);
    // the membrane stress is its breakdown; the transfer term is the r-term of group 2
    EXPECT_LT(test::rel(*d.membrane_stress, *d.mem_oring + *d.mem_internal + *d.mem_transfer + *d.mem_unbalanced, s),
              1e-13);
    EXPECT_LT(test::rel(*d.mem_transfer, d.boundary_r_term.at(ForceGroup::membrane_grain), s), 1e-15);
    // the literal form (contact points on the left) leaves exactly the r-terms in the residual
    DecompositionOptions lit;
    lit.boundary_at_contact_points = true;
    const FrameDecomposition dl = decompose_frame(sc.frame, sc.meta, sc.geo, lit);
    EXPECT_LT(
        test::rel(*dl.eq4.residual,
                  d.boundary_r_term.at(ForceGroup::platen_grain) + d.boundary_r_term.at(ForceGroup::membrane_grain), s),
        1e-13);
    EXPECT_LT(test::rel(*dl.eq5.residual, d.boundary_r_term.at(ForceGroup::platen_grain), s), 1e-13);
  }
}

TEST(DecomposeFrame, PerturbedForcesGiveTheExpectedResiduals) {
  EquilibriumScene sc = equilibrium_scene(7);
  const double V = sc.geo.volume;
  const FrameDecomposition d0 = decompose_frame(sc.frame, sc.meta, sc.geo);
  const double s = scale_of(d0);
  // A grain contact force off by dF (the resultants no longer match): residual dF l^T / V in
  // Eqs. 4 and 5, none in Eq. 6.
  const Eigen::Vector3d dF(0.3, -0.2, 4.0);
  ForceSet& g3 = sc.frame.groups.at(ForceGroup::grain_grain);
  const Eigen::Vector3d l = g3.branch.col(17);
  g3.force.col(17) += dF;
  const FrameDecomposition d1 = decompose_frame(sc.frame, sc.meta, sc.geo);
  const Eigen::Matrix3d expect3 = dF * l.transpose() / V;
  EXPECT_LT(test::rel(*d1.eq4.residual, expect3, expect3.cwiseAbs().maxCoeff()), 1e-9);
  EXPECT_LT(test::rel(*d1.eq5.residual, expect3, expect3.cwiseAbs().maxCoeff()), 1e-9);
  EXPECT_LT(d1.eq6.residual_norm / s, 1e-13);
  EXPECT_NEAR(d1.eq4.residual_fraction, expect3.cwiseAbs().maxCoeff() / 50e3, 1e-9 * d1.eq4.residual_fraction);
  g3.force.col(17) -= dF;
  // A fluid force off by dF at node x: -dF x^T / V in Eqs. 5 and 6, none in Eq. 4.
  ForceSet& g5 = sc.frame.groups.at(ForceGroup::fluid_membrane);
  const Eigen::Vector3d x = g5.point.col(4);
  g5.force.col(4) += dF;
  const FrameDecomposition d2 = decompose_frame(sc.frame, sc.meta, sc.geo);
  const Eigen::Matrix3d expect5 = dF * x.transpose() / V;
  EXPECT_LT(d2.eq4.residual_norm / s, 1e-13);
  EXPECT_LT(test::rel(*d2.eq5.residual, -expect5, expect5.cwiseAbs().maxCoeff()), 1e-9);
  EXPECT_LT(test::rel(*d2.eq6.residual, -expect5, expect5.cwiseAbs().maxCoeff()), 1e-9);
  EXPECT_GT(d2.eq6.residual_norm, 100.0);  // Pa: clearly visible
}

TEST(DecomposeFrame, BondedMembraneTransferTermUsesTheSphereCentre) {
  const EquilibriumScene sc = equilibrium_scene(13, true);
  const FrameDecomposition d = decompose_frame(sc.frame, sc.meta, sc.geo);
  EXPECT_EQ(d.transfer_reference, "membrane_sphere_centre");
  const double s = scale_of(d);
  EXPECT_LT(d.eq5.residual_norm / s, 1e-13);
  EXPECT_LT(d.eq6.residual_norm / s, 1e-13);
  // With the contact points instead, the residual is -sum f (x) (x_sphere - x_contact) / V.
  DecompositionOptions cp;
  cp.transfer_reference = TransferReference::contact_point;
  const FrameDecomposition dc = decompose_frame(sc.frame, sc.meta, sc.geo, cp);
  EXPECT_EQ(dc.transfer_reference, "contact_point");
  const ForceSet& g2 = sc.frame.groups.at(ForceGroup::membrane_grain);
  Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < g2.size(); ++k) {
    const auto c = static_cast<Eigen::Index>(k);
    D += g2.force.col(c) * (sc.frame.membrane->node_position.col(g2.other[k]) - g2.point.col(c)).transpose();
  }
  const Eigen::Matrix3d expect = -D / sc.geo.volume;
  EXPECT_LT(test::rel(*dc.eq5.residual, expect, expect.cwiseAbs().maxCoeff()), 1e-9);
  EXPECT_LT(test::rel(*dc.eq6.residual, expect, expect.cwiseAbs().maxCoeff()), 1e-9);
  EXPECT_LT(dc.eq4.residual_norm / s, 1e-13);  // Eq. 4 does not involve the membrane side
}

TEST(DecomposeFrame, GravityEntersOnlyWhenTheRunHasIt) {
  EquilibriumScene sc = equilibrium_scene(9);
  // Add weights: each grain's platen force also carries m g, the resultant stays zero.
  const Eigen::Vector3d g(0, 0, -9.81);
  ForceSet& g1 = sc.frame.groups.at(ForceGroup::platen_grain);
  for (std::size_t k = 0; k < g1.size(); ++k)
    g1.force.col(static_cast<Eigen::Index>(k)) -= sc.frame.grains.mass(g1.body[k]) * g;
  // Without gravity in the run metadata the weight is unaccounted: Eq. 4 does not close.
  const FrameDecomposition d_no = decompose_frame(sc.frame, sc.meta, sc.geo);
  sc.meta.gravity = g;
  sc.frame.membrane->node_mass = Eigen::VectorXd::Zero(sc.frame.membrane->node_position.cols());
  const FrameDecomposition d_g = decompose_frame(sc.frame, sc.meta, sc.geo);
  const double s = scale_of(d_g);
  EXPECT_LT(d_g.eq4.residual_norm / s, 1e-13);
  EXPECT_LT(d_g.eq5.residual_norm / s, 1e-13);
  // the weight's moment: sum m g (x) x / V
  Eigen::Matrix3d w = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < sc.frame.grains.position.cols(); ++i)
    w += sc.frame.grains.mass(i) * g * sc.frame.grains.position.col(i).transpose();
  EXPECT_LT(test::rel(*d_no.eq4.residual, w / sc.geo.volume, (w / sc.geo.volume).cwiseAbs().maxCoeff()), 1e-6);
}

TEST(DecomposeFrame, InvariantsFollowThePhysicsNotes) {
  const Invariants v = invariants_from(300e3, 100e3);
  EXPECT_DOUBLE_EQ(v.q, 200e3);
  EXPECT_DOUBLE_EQ(v.p, 500e3 / 3);
  EXPECT_DOUBLE_EQ(v.q_over_p, 1.2);
  EXPECT_NEAR(v.phi, std::asin(0.5), 1e-15);  // 30 degrees
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  s.diagonal() << 90e3, 110e3, 300e3;
  EXPECT_DOUBLE_EQ(invariants_from(s).sigma_rad, 100e3);
  // An unknown side stays unknown: no phi of 90 deg, no q from a zero pressure.
  const Invariants u = invariants_from(300e3, NAN);
  EXPECT_EQ(u.sigma_ax, 300e3);
  EXPECT_TRUE(std::isnan(u.q) && std::isnan(u.p) && std::isnan(u.phi) && std::isnan(u.q_over_p));
}

TEST(DecomposeFrame, UnknownConfiningPressureLeavesThePressureTermsEmpty) {
  // Issue 15: a source without p (RunMeta::confining_pressure 0) gives no sigma_rad as measured,
  // no q/p/phi as measured, no closed form and no closure fractions -- absent, not 0 or 90 deg.
  Frame f = test::cubic_lattice(3, 3, 3, 1e-3, 50e3, 50e3, 120e3);
  FrameGeometry geo;
  geo.volume = 6e-3 * 6e-3 * 6e-3;
  geo.height = 6e-3;
  geo.a_end = 36e-6;
  RunMeta meta;
  const FrameDecomposition d = decompose_frame(f, meta, geo);
  EXPECT_NEAR(d.measured_inv.sigma_ax, 120e3, 1e-6);  // from the platen forces: no p needed
  for (double v : {d.measured_inv.sigma_rad, d.measured_inv.q, d.measured_inv.p, d.measured_inv.phi, d.delta_q,
                   d.delta_p, d.applied_zz_closed_form, d.eq4.residual_fraction})
    EXPECT_TRUE(std::isnan(v));
  EXPECT_FALSE(std::isnan(d.internal_inv.phi));  // the internal stress does not need p
  bool said = false;
  for (const std::string& n : d.notes) said = said || n.find("confining pressure unknown") != std::string::npos;
  EXPECT_TRUE(said);
  // The particle-centred Love-Weber stress over all contacts: the lattice's stress exactly.
  ASSERT_TRUE(d.sigma_lw);
  EXPECT_NEAR((*d.sigma_lw)(2, 2), 120e3, 1e-6);
  EXPECT_NEAR((*d.sigma_lw)(0, 0), 50e3, 1e-6);
  meta.confining_pressure = 50e3;
  const FrameDecomposition dp = decompose_frame(f, meta, geo);
  EXPECT_DOUBLE_EQ(dp.measured_inv.sigma_rad, 50e3);
  EXPECT_NEAR(dp.measured_inv.q, 70e3, 1e-6);
}

}  // namespace
}  // namespace tx::corrections
